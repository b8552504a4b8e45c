//! Batch kernels of `position` and `fk`: `L` configurations per iteration.
//!
//! Each joint's angle is gathered from `L` rows into one `[f64; L]`, its sine and
//! cosine come from [`sincos_lanes`], and the per-joint formulas of [`crate::fk`]
//! (`apply_trig`, `step_model`) run once per lane over structure-of-arrays state,
//! a loop the compiler vectorises. The formulas and the trig are the scalar path's,
//! lane by lane, so a batch equals single calls bit for bit; rows left over after
//! the last full group of `L` take the scalar path itself.

use crate::dh::{Chain, JointKind, Model};
use crate::fk::{apply_trig, step_model, DH_MODIFIED, DH_STANDARD, GENERAL};
use crate::geometry::Pose;
use crate::simd::LaneKernel;
use crate::trig::sincos_lanes;

/// `(sin θ, cos θ, d)` of joint `i` in every lane, from `L` rows of `n` values.
#[inline(always)]
fn joint_trig_lanes<const L: usize>(
    chain: &Chain,
    i: usize,
    q: &[f64],
) -> ([f64; L], [f64; L], [f64; L]) {
    let n = chain.dof();
    let j = &chain.consts[i];
    let mut v = [0.0; L];
    for (l, v) in v.iter_mut().enumerate() {
        *v = q[l * n + i];
    }
    match j.kind {
        JointKind::Revolute => {
            let (s, c) = sincos_lanes(&v.map(|qi| j.theta + qi));
            (s, c, [j.d; L])
        }
        JointKind::Prismatic => ([j.st; L], [j.ct; L], v.map(|qi| j.d + qi)),
    }
}

/// A pose per lane, structure of arrays: `c[k][l]` is entry `k` (x, y, z,
/// translation columns, 3 each) of lane `l`.
struct PoseLanes<const L: usize> {
    c: [[f64; L]; 12],
}

impl<const L: usize> PoseLanes<L> {
    #[inline(always)]
    fn splat(p: &Pose) -> Self {
        let mut c = [[0.0; L]; 12];
        for (k, v) in [p.x, p.y, p.z, p.translation].iter().flatten().enumerate() {
            c[k] = [*v; L];
        }
        PoseLanes { c }
    }

    #[inline(always)]
    fn get(&self, l: usize) -> Pose {
        let col = |k: usize| [self.c[k][l], self.c[k + 1][l], self.c[k + 2][l]];
        Pose {
            x: col(0),
            y: col(3),
            z: col(6),
            translation: col(9),
        }
    }

    #[inline(always)]
    fn set(&mut self, l: usize, p: &Pose) {
        for (k, v) in [p.x, p.y, p.z, p.translation].iter().flatten().enumerate() {
            self.c[k][l] = *v;
        }
    }
}

impl Chain {
    /// Tool positions of `L` rows of `q` into `L` rows of `out` (3 each): the
    /// operations of [`Chain::position_unchecked`] in every lane.
    #[inline(always)]
    fn position_lanes<const L: usize, const M: u8>(&self, q: &[f64], out: &mut [f64]) {
        let t = self.tool_point();
        let mut v = [[t[0]; L], [t[1]; L], [t[2]; L]];
        for i in (0..self.dof()).rev() {
            let (s, c, d) = joint_trig_lanes::<L>(self, i, q);
            let j = &self.consts[i];
            for l in 0..L {
                let w = apply_trig::<M>(j, (s[l], c[l], d[l]), [v[0][l], v[1][l], v[2][l]]);
                (v[0][l], v[1][l], v[2][l]) = (w[0], w[1], w[2]);
            }
        }
        for (l, o) in out.chunks_exact_mut(3).enumerate() {
            let p = [v[0][l], v[1][l], v[2][l]];
            o.copy_from_slice(&match &self.pre {
                Some(b) => b.apply(&p),
                None => p,
            });
        }
    }

    /// Tool poses of `L` rows of `q` into `L` row-major 4×4 blocks of `out`: the
    /// operations of [`Chain::fk_unchecked`] in every lane.
    #[inline(always)]
    fn fk_lanes<const L: usize, const M: u8>(&self, q: &[f64], out: &mut [f64]) {
        let mut f = PoseLanes::<L>::splat(&self.pre.unwrap_or(Pose::IDENTITY));
        for i in 0..self.dof() {
            let (s, c, d) = joint_trig_lanes::<L>(self, i, q);
            let j = &self.consts[i];
            for l in 0..L {
                let p = step_model::<M>(&f.get(l), j, (s[l], c[l], d[l]));
                f.set(l, &p);
            }
        }
        for (l, o) in out.chunks_exact_mut(16).enumerate() {
            self.finish(&f.get(l)).write_row_major(o);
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
