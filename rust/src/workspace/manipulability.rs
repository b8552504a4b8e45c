//! Yoshikawa manipulability of the position Jacobian, one configuration or in lanes.

use crate::kin::by_model;
use crate::kin::{step_any, Pose, DH_STANDARD};
use crate::math::{Lanes, Real};
use crate::model::{Chain, JointKind};
use crate::simd::trig::sincos_lanes;
use crate::simd::LaneKernel;
use crate::workspace::voxel::VoxelIndex;
use crate::workspace::Grid;

/// Lower triangle of `J_v J_vᵀ`, accumulated one column at a time; on [`Lanes`],
/// `L` configurations at once with the scalar operations in every lane.
#[derive(Default, Clone, Copy)]
pub(crate) struct Gram<R = f64> {
    pub(crate) g: [R; 6],
}

impl<R: Real> Gram<R> {
    /// The zero matrix.
    #[inline(always)]
    pub(crate) fn zero() -> Self {
        Gram {
            g: [R::splat(0.0); 6],
        }
    }

    #[inline(always)]
    pub(crate) fn add(&mut self, c: &[R; 3]) {
        let g = &mut self.g;
        g[0] = g[0] + c[0] * c[0];
        g[1] = g[1] + c[0] * c[1];
        g[2] = g[2] + c[0] * c[2];
        g[3] = g[3] + c[1] * c[1];
        g[4] = g[4] + c[1] * c[2];
        g[5] = g[5] + c[2] * c[2];
    }

    /// The determinant, as rounded (negative at singularities).
    #[inline(always)]
    fn raw_det(&self) -> R {
        let [a, b, c, d, e, f] = self.g;
        a * (d * f - e * e) - b * (b * f - e * c) + c * (b * e - d * c)
    }
}

impl Gram {
    /// `det`, with a negative determinant (rounding at singularities) as 0: the
    /// square of [`Gram::yoshikawa`]. Maps keep the largest per voxel and take the
    /// root at the end (the root is monotonic and correctly rounded, so the result
    /// is the same, without a root per configuration).
    #[inline(always)]
    pub(crate) fn det(&self) -> f64 {
        self.raw_det().max(0.0)
    }

    /// `sqrt(det)`, with a negative determinant (rounding at singularities) as 0.
    #[inline(always)]
    fn yoshikawa(&self) -> f64 {
        self.det().sqrt()
    }
}

impl<const L: usize> Gram<Lanes<L>> {
    /// [`Gram::det`] of every lane into `out` (its first `L` values at most).
    #[inline(always)]
    fn det_into(&self, out: &mut [f64]) {
        let d = self.raw_det().0;
        // index loop: see `trig::sincos_lanes`
        for l in 0..L.min(out.len()) {
            out[l] = d[l].max(0.0);
        }
    }
}

/// The linear part of [`crate::kin::axis_column`] on any [`Real`]: `z × (p − o)` for a
/// revolute joint, `z` for a prismatic one (the same operations per lane).
#[inline(always)]
fn linear_column<R: Real>(kind: JointKind, z: &[R; 3], o: &[R; 3], p: &[R; 3]) -> [R; 3] {
    match kind {
        JointKind::Revolute => {
            let d = [p[0] - o[0], p[1] - o[1], p[2] - o[2]];
            [
                z[1] * d[2] - z[2] * d[1],
                z[2] * d[0] - z[0] * d[2],
                z[0] * d[1] - z[1] * d[0],
            ]
        }
        JointKind::Prismatic => *z,
    }
}

/// Squared manipulability ([`Gram::det`]) and voxel of the grid's tail points
/// `first ..` of one prefix
/// pose `f`: the tabulated Gram matrix of the tail joints' columns plus the
/// prefix joints' columns (axes `zp` through the points `op`), all in frame `m`
/// (the Gram determinant does not depend on the frame). Output: the `K` values
/// of `w`, then the `K` voxel indices.
pub(crate) struct TailManip<'a> {
    pub(crate) grid: &'a Grid,
    pub(crate) zp: &'a [[f64; 3]],
    pub(crate) op: &'a [[f64; 3]],
    pub(crate) first: usize,
    pub(crate) f: &'a Pose,
    pub(crate) index: VoxelIndex<'a>,
}

impl TailManip<'_> {
    /// Tail points `k .. k + L` into `w` and `idx` (`L` each).
    #[inline(always)]
    #[allow(clippy::needless_range_loop)]
    pub(crate) fn lanes<const L: usize>(&self, k: usize, w: &mut [f64], idx: &mut [f64]) {
        let g = self.grid;
        let kinds = g.chain.joint_kinds();
        // Index loops, no closures: see `trig::sincos_lanes`.
        let mut v = [Lanes([0.0; L]); 3];
        for c in 0..3 {
            v[c] = Lanes(lanes_at(&g.tail_xyz[c], k));
        }
        let mut gram = Gram::<Lanes<L>>::zero();
        for e in 0..6 {
            gram.g[e] = Lanes(lanes_at(&g.tail_gram[e], k));
        }
        for j in 0..self.zp.len() {
            let (z, o) = (splat3(&self.zp[j]), splat3(&self.op[j]));
            gram.add(&linear_column(kinds[j], &z, &o, &v));
        }
        gram.det_into(w);
        let p = self.f.splat::<Lanes<L>>().apply(&v);
        for l in 0..L {
            idx[l] = self.index.one([p[0].0[l], p[1].0[l], p[2].0[l]]).0;
        }
    }
}

/// `xs[k .. k + L]` as an array.
#[inline(always)]
pub(crate) fn lanes_at<const L: usize>(xs: &[f64], k: usize) -> [f64; L] {
    let mut r = [0.0; L];
    r.copy_from_slice(&xs[k..k + L]);
    r
}

/// `v` in every lane.
#[inline(always)]
fn splat3<const L: usize>(v: &[f64; 3]) -> [Lanes<L>; 3] {
    [Lanes::splat(v[0]), Lanes::splat(v[1]), Lanes::splat(v[2])]
}

impl LaneKernel for TailManip<'_> {
    #[inline(always)]
    fn run<const L: usize>(&self, _: &[f64], out: &mut [f64]) {
        let len = out.len() / 2;
        let (w, idx) = out.split_at_mut(len);
        let full = len / L * L;
        for c in (0..full).step_by(L) {
            self.lanes::<L>(self.first + c, &mut w[c..c + L], &mut idx[c..c + L]);
        }
        for c in full..len {
            self.lanes::<1>(self.first + c, &mut w[c..=c], &mut idx[c..=c]);
        }
    }
}

/// The squared manipulability ([`Gram::det`]) of rows `q` (row-major, `n` each)
/// whose tool positions are `pos` into `w`, through `rows` (scratch of at least `(n + 3)` per row).
pub(crate) fn manipulability_rows(
    chain: &Chain,
    q: &[f64],
    pos: &[f64],
    rows: &mut [f64],
    w: &mut [f64],
) {
    let n = chain.dof();
    let rows = &mut rows[..w.len() * (n + 3)];
    for ((r, q), p) in rows
        .chunks_exact_mut(n + 3)
        .zip(q.chunks_exact(n))
        .zip(pos.chunks_exact(3))
    {
        r[..n].copy_from_slice(q);
        r[n..].copy_from_slice(p);
    }
    crate::simd::run(&ManipRows(chain), rows, w);
}

/// The squared Yoshikawa manipulability ([`Gram::det`]) of rows `(q, p)` (`n + 3`
/// values: a configuration and its tool position) into one value per row: the evaluation frames of the chain
/// one joint at a time, each joint's column `axis × (p − point)` (or the axis)
/// added to the Gram matrix as soon as its frame is known, `L` rows at a time as
/// whole-lane arithmetic on [`Pose<Lanes<L>>`] (the scalar operations in every lane).
pub(crate) struct ManipRows<'a>(pub(crate) &'a Chain);

impl ManipRows<'_> {
    /// `(sin θ, cos θ, d)` of joint `i` in every lane, from `L` rows of `w` values.
    #[inline(always)]
    pub(crate) fn trig<const L: usize>(
        &self,
        i: usize,
        rows: &[f64],
        w: usize,
    ) -> (Lanes<L>, Lanes<L>, Lanes<L>) {
        let j = &self.0.consts[i];
        // Index loops, no closures: see `trig::sincos_lanes`.
        let mut v = [0.0; L];
        for l in 0..L {
            v[l] = rows[l * w + i];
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

    #[inline(always)]
    #[allow(clippy::needless_range_loop)]
    pub(crate) fn lanes<const L: usize, const M: u8>(&self, rows: &[f64], out: &mut [f64]) {
        let chain = self.0;
        let n = chain.dof();
        let w = n + 3;
        let kinds = chain.joint_kinds();
        let mut p = [Lanes([0.0; L]); 3];
        for l in 0..L {
            for k in 0..3 {
                p[k].0[l] = rows[l * w + n + k];
            }
        }
        let mut f: Pose<Lanes<L>> = chain.base().splat();
        let mut gram = Gram::<Lanes<L>>::zero();
        let standard = M == DH_STANDARD;
        for i in 0..n {
            if standard {
                gram.add(&linear_column(kinds[i], &f.z, &f.translation, &p));
            }
            f = step_any::<M, Lanes<L>>(&f, &chain.consts[i], self.trig(i, rows, w));
            if !standard {
                gram.add(&linear_column(kinds[i], &f.z, &f.translation, &p));
            }
        }
        gram.det_into(out);
    }

    #[inline(always)]
    pub(crate) fn groups<const L: usize, const M: u8>(&self, rows: &[f64], out: &mut [f64]) {
        let w = self.0.dof() + 3;
        let full = out.len() / L * L;
        let (head, rest) = out.split_at_mut(full);
        for (r, o) in rows.chunks_exact(L * w).zip(head.chunks_exact_mut(L)) {
            self.lanes::<L, M>(r, o);
        }
        for (r, o) in rows[full * w..]
            .chunks_exact(w)
            .zip(rest.chunks_exact_mut(1))
        {
            self.lanes::<1, M>(r, o);
        }
    }
}

impl LaneKernel for ManipRows<'_> {
    #[inline(always)]
    fn run<const L: usize>(&self, rows: &[f64], out: &mut [f64]) {
        by_model!(self.0.model, M => self.groups::<L, M>(rows, out))
    }
}

/// Yoshikawa manipulability `sqrt(det(J_v J_vᵀ))` of the position Jacobian, from
/// the frames of one configuration (see [`Chain::frames_into`]).
///
/// # Examples
/// ```
/// use arm5dof::{workspace::manipulability::manipulability_from_frames, Chain, Pose};
/// let arm = Chain::paper_arm();
/// let mut frames = vec![Pose::IDENTITY; 6];
/// arm.frames_into(&[0.3, 50.0, 0.4, 0.2, 0.1], &mut frames);
/// assert!(manipulability_from_frames(&arm, &frames) > 0.0);
/// ```
pub fn manipulability_from_frames(chain: &Chain, frames: &[Pose]) -> f64 {
    let p = frames[chain.dof()].translation;
    let mut g = Gram::default();
    for i in 0..chain.dof() {
        g.add(&chain.jacobian_column(i, frames, &p).0);
    }
    g.yoshikawa()
}
