//! Where restarts start: the sampling box of a joint and the quasi-random draws.

// Index loops mirror the matrix formulas (rows × joints) and stay readable.
#![allow(clippy::needless_range_loop)]

use crate::math::SplitMix64;
use crate::math::{radical_inverse, PRIMES};
use crate::model::{Chain, JointKind};

/// The finite box restarts sample joint `i` from.
///
/// Finite limits: the limits themselves. A revolute joint with one infinite limit
/// takes one turn (2π) from its finite limit, with both infinite `[−π, π]`. A
/// prismatic joint takes the length `reach` (see [`Chain::sample_length`]) from its
/// finite limit, or `[−reach, reach]`.
pub fn sample_box(kind: JointKind, lo: f64, hi: f64, reach: f64) -> (f64, f64) {
    let span = match kind {
        JointKind::Revolute => 2.0 * std::f64::consts::PI,
        JointKind::Prismatic => reach,
    };
    match (lo.is_finite(), hi.is_finite()) {
        (true, true) => (lo, hi),
        (true, false) => (lo, lo + span),
        (false, true) => (hi - span, hi),
        (false, false) => (-0.5 * span, 0.5 * span),
    }
}

/// The restart configurations: a Halton sequence over the joint box (one prime base
/// per joint, Halton 1960), shifted modulo 1 by a seeded random vector
/// (Cranley–Patterson rotation, 1976), so points cover the box evenly, a seed picks
/// one of infinitely many such sequences, and the same stream serves every target.
/// Joints beyond the prime table take SplitMix64 numbers. In the box of
/// [`sample_box`].
#[derive(Debug, Clone)]
pub(super) struct RestartDraw {
    pub(super) rng: SplitMix64,
    pub(super) shift: [f64; PRIMES.len()],
    pub(super) k: u64,
}

impl RestartDraw {
    pub(super) fn new(seed: u64) -> Self {
        let mut rng = SplitMix64(seed);
        let mut shift = [0.0; PRIMES.len()];
        for s in shift.iter_mut() {
            *s = rng.next_f64();
        }
        RestartDraw { rng, shift, k: 0 }
    }

    /// The next configuration into `out`.
    pub(super) fn next_into(
        &mut self,
        chain: &Chain,
        lower: &[f64],
        upper: &[f64],
        reach: f64,
        out: &mut [f64],
    ) {
        self.k += 1;
        for (i, (t, kind)) in out.iter_mut().zip(chain.joint_kinds()).enumerate() {
            let u = match (PRIMES.get(i), self.shift.get(i)) {
                (Some(&b), Some(&sh)) => (radical_inverse(self.k, b) + sh).fract(),
                _ => self.rng.next_f64(),
            };
            let (lo, hi) = sample_box(*kind, lower[i], upper[i], reach);
            *t = lo + (hi - lo) * u;
        }
    }
}
