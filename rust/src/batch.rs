//! Batch kernels of `position` and `fk`: `L` configurations per iteration.
//!
//! Each joint's angle is gathered from `L` rows into one [`Lanes`], its sine and
//! cosine come from [`sincos_lanes`], and the per-joint formulas of [`crate::fk`]
//! (`apply_any`, `step_any`, the very text the scalar path runs on `f64`) run on
//! structure-of-arrays state, each operation a whole-lane vector operation. The
//! formulas and the trig are the scalar path's, so a batch equals single calls bit
//! for bit; rows left over after the last full group of `L` take the scalar path
//! itself.

use crate::dh::{Chain, JointKind, Model};
use crate::fk::{apply_any, step_any, DH_MODIFIED, DH_STANDARD, GENERAL};
use crate::geometry::{Lanes, Pose, Real};
use crate::simd::LaneKernel;
use crate::trig::sincos_lanes;

/// `(sin θ, cos θ, d)` of joint `i` in every lane, from `L` rows of `n` values.
#[inline(always)]
fn joint_trig_lanes<const L: usize>(
    chain: &Chain,
    i: usize,
    q: &[f64],
) -> (Lanes<L>, Lanes<L>, Lanes<L>) {
    let n = chain.dof();
    let j = &chain.consts[i];
    let mut v = [0.0; L];
    for l in 0..L {
        v[l] = q[l * n + i];
    }
    match j.kind {
        JointKind::Revolute => {
            let (s, c) = sincos_lanes(&(Lanes::splat(j.theta) + Lanes(v)).0);
            (Lanes(s), Lanes(c), Lanes::splat(j.d))
        }
        JointKind::Prismatic => (
            Lanes::splat(j.st),
            Lanes::splat(j.ct),
            Lanes::splat(j.d) + Lanes(v),
        ),
    }
}

impl Chain {
    /// Tool positions of `L` rows of `q` into `L` rows of `out` (3 each): the
    /// operations of [`Chain::position_unchecked`] in every lane.
    #[inline(always)]
    fn position_lanes<const L: usize, const M: u8>(&self, q: &[f64], out: &mut [f64]) {
        let t = self.tool_point();
        let mut v = [Lanes::splat(t[0]), Lanes::splat(t[1]), Lanes::splat(t[2])];
        for i in (0..self.dof()).rev() {
            v = apply_any::<M, Lanes<L>>(&self.consts[i], joint_trig_lanes(self, i, q), v);
        }
        if let Some(b) = &self.pre {
            v = b.splat().apply(&v);
        }
        for (l, o) in out.chunks_exact_mut(3).enumerate() {
            for k in 0..3 {
                o[k] = v[k].0[l];
            }
        }
    }

    /// Tool poses of `L` rows of `q` into `L` row-major 4×4 blocks of `out`: the
    /// operations of [`Chain::fk_unchecked`] in every lane.
    #[inline(always)]
    fn fk_lanes<const L: usize, const M: u8>(&self, q: &[f64], out: &mut [f64]) {
        let mut f: Pose<Lanes<L>> = self.pre.unwrap_or(Pose::IDENTITY).splat();
        for i in 0..self.dof() {
            f = step_any::<M, Lanes<L>>(&f, &self.consts[i], joint_trig_lanes(self, i, q));
        }
        let f = self.finish(&f);
        for (l, o) in out.chunks_exact_mut(16).enumerate() {
            f.lane(l).write_row_major(o);
        }
    }
}

/// What a batch computes per row: `OUT` output values, `L` rows at a time for a
/// model `M` (one of the `fk` module's model constants), or one row.
pub(crate) trait RowKernel {
    const OUT: usize;
    fn lanes<const L: usize, const M: u8>(c: &Chain, q: &[f64], out: &mut [f64]);
    fn single(c: &Chain, q: &[f64], out: &mut [f64]);
}

/// [`Chain::position_batch`]'s rows.
pub(crate) struct Position;

impl RowKernel for Position {
    const OUT: usize = 3;
    #[inline(always)]
    fn lanes<const L: usize, const M: u8>(c: &Chain, q: &[f64], out: &mut [f64]) {
        c.position_lanes::<L, M>(q, out)
    }
    #[inline(always)]
    fn single(c: &Chain, q: &[f64], out: &mut [f64]) {
        out.copy_from_slice(&c.position_unchecked(q))
    }
}

/// [`Chain::fk_batch`]'s rows.
pub(crate) struct Fk;

impl RowKernel for Fk {
    const OUT: usize = 16;
    #[inline(always)]
    fn lanes<const L: usize, const M: u8>(c: &Chain, q: &[f64], out: &mut [f64]) {
        c.fk_lanes::<L, M>(q, out)
    }
    #[inline(always)]
    fn single(c: &Chain, q: &[f64], out: &mut [f64]) {
        c.fk_unchecked(q).write_row_major(out)
    }
}

/// A chain's batch of `R` rows as a [`LaneKernel`].
pub(crate) struct Batch<'a, R>(pub &'a Chain, pub R);

impl<R: RowKernel> LaneKernel for Batch<'_, R> {
    #[inline(always)]
    fn run<const L: usize>(&self, q: &[f64], out: &mut [f64]) {
        match self.0.model {
            Model::DhStandard => by_groups::<L, DH_STANDARD, R>(self.0, q, out),
            Model::DhModified => by_groups::<L, DH_MODIFIED, R>(self.0, q, out),
            Model::General => by_groups::<L, GENERAL, R>(self.0, q, out),
        }
    }
}

/// Rows of `q` into rows of `out`: groups of `L` by [`RowKernel::lanes`], the
/// leftover rows by [`RowKernel::single`].
#[inline(always)]
fn by_groups<const L: usize, const M: u8, R: RowKernel>(c: &Chain, q: &[f64], out: &mut [f64]) {
    let (n_in, n_out) = (c.dof(), R::OUT);
    let rows = (q.len() / n_in).min(out.len() / n_out);
    let full = rows / L * L;
    let (qg, qr) = q[..rows * n_in].split_at(full * n_in);
    let (og, or) = out[..rows * n_out].split_at_mut(full * n_out);
    for (qi, oi) in qg
        .chunks_exact(L * n_in)
        .zip(og.chunks_exact_mut(L * n_out))
    {
        R::lanes::<L, M>(c, qi, oi);
    }
    for (qi, oi) in qr.chunks_exact(n_in).zip(or.chunks_exact_mut(n_out)) {
        R::single(c, qi, oi);
    }
}

#[cfg(test)]
mod tests {
    use crate::simd::{run_with, Isa};
    use crate::{Chain, Pose};

    fn bits(v: &[f64]) -> Vec<u64> {
        v.iter().map(|x| x.to_bits()).collect()
    }

    fn isas() -> Vec<Isa> {
        let mut v = vec![Isa::Baseline];
        #[cfg(target_arch = "x86_64")]
        {
            if std::is_x86_feature_detected!("avx2") {
                v.push(Isa::Avx2);
            }
            if std::is_x86_feature_detected!("avx512f") {
                v.push(Isa::Avx512);
            }
        }
        v
    }

    /// Every width, every model, with base and tool, and row counts that leave
    /// remainders: each row equals the single call bit for bit.
    #[test]
    fn every_width_equals_single_calls_bit_for_bit() {
        let paper = Chain::paper_arm();
        let dh = paper
            .with_base(Pose::from_xyz_rpy([1.0, -2.0, 0.5], [0.1, 0.2, 0.3]))
            .unwrap()
            .with_tool(Pose::from_xyz_rpy([0.0, 0.0, 3.0], [0.4, 0.0, 0.0]))
            .unwrap();
        let j = |x: f64, axis: [f64; 3]| crate::Joint {
            kind: crate::JointKind::Revolute,
            origin: Pose::from_xyz_rpy([x, 0.1, 0.2], [0.3, -0.2, 0.1]),
            axis,
        };
        let general = Chain::general(
            vec![
                j(0.0, [0.0, 0.0, 1.0]),
                j(1.0, [0.0, 1.0, 0.0]),
                j(0.5, [0.3, 0.4, 0.5]),
            ],
            Pose::from_xyz_rpy([0.2, 0.0, 0.0], [0.0; 3]),
            vec![-3.0; 3],
            vec![3.0; 3],
        )
        .unwrap();
        for arm in [&paper, &dh, &general] {
            let n = arm.dof();
            let rows = 37;
            let qs: Vec<f64> = (0..rows * n)
                .map(|k| ((k * 7919) % 1000) as f64 * 0.006 - 2.0)
                .collect();
            for isa in isas() {
                let mut pos = vec![0.0; rows * 3];
                run_with(isa, &super::Batch(arm, super::Position), &qs, &mut pos);
                let mut fk = vec![0.0; rows * 16];
                run_with(isa, &super::Batch(arm, super::Fk), &qs, &mut fk);
                for (r, q) in qs.chunks_exact(n).enumerate() {
                    let p = arm.position_unchecked(q);
                    assert_eq!(bits(&pos[3 * r..3 * r + 3]), bits(&p), "{isa:?} row {r}");
                    let mut m = [0.0; 16];
                    arm.fk_unchecked(q).write_row_major(&mut m);
                    assert_eq!(bits(&fk[16 * r..16 * r + 16]), bits(&m), "{isa:?} row {r}");
                }
            }
        }
    }
}
