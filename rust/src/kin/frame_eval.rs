//! Frames and joint axes of one configuration with vectorised sines and cosines.

// Index loops mirror the matrix formulas (rows × joints) and stay readable.
#![allow(clippy::needless_range_loop)]

use crate::kin::{step_any, Pose, DH_STANDARD};
use crate::model::{Chain, JointKind, Model};
use crate::simd::trig::sincos_lanes;

/// The frames of a configuration, [`Chain::frames_into`] bit for bit, with the
/// sines and cosines of the revolute joints evaluated four at a time in vector
/// lanes ([`sincos_lanes`], whose every lane equals the single-angle `sincos`).
#[derive(Debug, Clone)]
pub(crate) struct FrameEval {
    /// The revolute joints: index, offset `θ`, `d`.
    pub(crate) revolute: Vec<(usize, f64, f64)>,
    /// The prismatic joints: index, `sin θ`, `cos θ`, offset `d`.
    pub(crate) prismatic: Vec<(usize, f64, f64, f64)>,
    /// Per joint `(sin θ, cos θ, d)`, as `kin::joint_trig`.
    pub(crate) trig: Vec<(f64, f64, f64)>,
}

impl FrameEval {
    pub(crate) fn new(chain: &Chain) -> Self {
        let joints = chain.consts.iter().enumerate();
        FrameEval {
            revolute: (joints.clone())
                .filter(|(_, j)| j.kind == JointKind::Revolute)
                .map(|(i, j)| (i, j.theta, j.d))
                .collect(),
            prismatic: joints
                .filter(|(_, j)| j.kind == JointKind::Prismatic)
                .map(|(i, j)| (i, j.st, j.ct, j.d))
                .collect(),
            trig: vec![(0.0, 1.0, 0.0); chain.joint_count()],
        }
    }

    /// Every joint's `(sin θ, cos θ, d)` at the configuration `q` into
    /// `self.trig` (through the couplings, [`Chain::with_joint_values`]).
    #[inline(always)]
    fn trig_into(&mut self, chain: &Chain, q: &[f64]) {
        chain.with_joint_values(q, |q| self.trig_full(chain, q))
    }

    #[inline(always)]
    fn trig_full(&mut self, chain: &Chain, q: &[f64]) {
        let n = chain.joint_count();
        let (q, trig) = (&q[..n], &mut self.trig[..n]);
        for &(i, st, ct, d) in &self.prismatic {
            trig[i] = (st, ct, d + q[i]);
        }
        for chunk in self.revolute.chunks(TRIG_LANES) {
            let mut x = [0.0; TRIG_LANES];
            for (l, &(i, theta, _)) in chunk.iter().enumerate() {
                x[l] = theta + q[i];
            }
            let (s, c) = sincos_lanes(&x);
            for (l, &(i, _, d)) in chunk.iter().enumerate() {
                trig[i] = (s[l], c[l], d);
            }
        }
    }

    /// Every frame of `q` into `frames` (length `m + 1`, `m` =
    /// [`Chain::joint_count`]), as [`Chain::frames_into`].
    pub(crate) fn frames_into(&mut self, chain: &Chain, q: &[f64], frames: &mut [Pose]) {
        self.trig_into(chain, q);
        let n = chain.joint_count();
        let (frames, trig) = (&mut frames[..n + 1], &self.trig[..n]);
        let mut f = chain.base();
        frames[0] = f;
        for i in 0..n {
            f = chain.step_trig(i, &f, trig[i]);
            frames[i + 1] = chain.reported(i, &f);
        }
    }
}

impl FrameEval {
    /// The tool position of `q`; per joint its unit axis and a point on it (the z
    /// axis and origin of its evaluation frame, [`Chain::eval_column`]) into `axes`
    /// (one per joint of the full vector, [`Chain::joint_count`]).
    #[inline(always)]
    pub(crate) fn axes_into(
        &mut self,
        chain: &Chain,
        q: &[f64],
        axes: &mut [[[f64; 3]; 2]],
    ) -> [f64; 3] {
        self.trig_into(chain, q);
        let n = chain.joint_count();
        let (axes, trig) = (&mut axes[..n], &self.trig[..n]);
        // standard DH: joint i turns about z_{i-1}; modified DH and general
        // chains: about the z axis of the frame the joint produces
        if chain.model == Model::DhStandard {
            return axes_dh_standard(chain, trig, axes);
        }
        let before = false;
        let mut f = chain.base();
        for i in 0..n {
            if before {
                axes[i] = [f.z, f.translation];
            }
            f = chain.step_trig(i, &f, trig[i]);
            if !before {
                axes[i] = [f.z, f.translation];
            }
        }
        match &chain.post {
            Some(t) => f.apply(&t.translation),
            None => f.translation,
        }
    }
}

/// [`FrameEval::axes_into`] of a standard DH chain: the steps of `kin::step_any`,
/// the tool point after the last.
fn axes_dh_standard(
    chain: &Chain,
    trig: &[(f64, f64, f64)],
    axes: &mut [[[f64; 3]; 2]],
) -> [f64; 3] {
    let n = axes.len();
    let (consts, trig) = (&chain.consts[..n], &trig[..n]);
    let mut f = chain.base();
    for i in 0..n {
        axes[i] = [f.z, f.translation];
        f = step_any::<DH_STANDARD, f64>(&f, &consts[i], trig[i]);
    }
    match &chain.post {
        Some(tool) => f.apply(&tool.translation),
        None => f.translation,
    }
}

/// Revolute joints whose sines and cosines [`FrameEval`] evaluates together.
const TRIG_LANES: usize = 4;
