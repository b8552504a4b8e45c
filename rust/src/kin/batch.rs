//! Batch kernels of `position` and `fk`: `V::L` configurations per iteration.
//!
//! Each joint's angle is gathered from `V::L` rows into one [`Vector`], its sine
//! and cosine come from [`sincos_vector`], and the per-joint formulas of
//! [`crate::fk`] (`apply_any`, `step_any`, the very text the scalar path runs on
//! `f64`) run on structure-of-arrays state, each operation a whole-vector
//! operation. The formulas and the trig are the scalar path's, so a batch equals
//! single calls bit for bit; rows left over after the last full group of `V::L`
//! take the scalar path itself.

use crate::kin::by_model;
use crate::kin::joint::{apply_any, step_any};
use crate::math::Pose;
use crate::model::{Chain, JointKind};
use crate::par::first_non_finite;
use crate::simd::sincos_vector;
use crate::simd::{fence_streams, Vector, VectorKernel, MAX_LANES};
use std::cell::Cell;
use std::marker::PhantomData;

/// `(sin θ, cos θ, d)` of joint `i` in every lane, from `V::L` rows of the full
/// joint vector ([`Chain::joint_count`] values); adds `q − q` of each value to `bad` (0 for a finite value, NaN
/// otherwise), so that a batch checks its input's finiteness on the values it
/// loads anyway.
#[allow(clippy::needless_range_loop)] // index loops: see `trig::sincos_lanes`
#[inline(always)]
fn joint_trig_lanes<V: Vector>(chain: &Chain, i: usize, q: &[f64], bad: &mut V) -> (V, V, V) {
    let n = chain.joint_count();
    let j = &chain.consts[i];
    let mut g = [0.0; MAX_LANES];
    for l in 0..V::L {
        g[l] = q[l * n + i];
    }
    let v = V::load(&g);
    #[allow(clippy::eq_op)] // v − v: 0 for a finite value, NaN otherwise
    {
        *bad = *bad + (v - v);
    }
    match j.kind {
        JointKind::Revolute => {
            let (s, c) = sincos_vector(V::splat(j.theta) + v);
            (s, c, V::splat(j.d))
        }
        JointKind::Prismatic => (V::splat(j.st), V::splat(j.ct), V::splat(j.d) + v),
    }
}

/// The lanes of `v` as arrays, `m[k][l]` lane `l` of `v[k]`.
#[inline(always)]
fn lanes_of<V: Vector, const K: usize>(v: &[V; K]) -> [[f64; MAX_LANES]; K] {
    let mut m = [[0.0; MAX_LANES]; K];
    for k in 0..K {
        v[k].store(&mut m[k]);
    }
    m
}

impl Chain {
    /// Tool positions of `V::L` rows of `q` into `V::L` rows of `out` (3 each):
    /// the operations of [`Chain::position_unchecked`] in every lane.
    #[inline(always)]
    fn position_lanes<V: Vector, const M: u8>(&self, q: &[f64], out: &mut [f64], bad: &mut V) {
        let t = self.tool_point();
        let mut v = [V::splat(t[0]), V::splat(t[1]), V::splat(t[2])];
        for i in (0..self.joint_count()).rev() {
            v = apply_any::<M, V>(&self.consts[i], joint_trig_lanes(self, i, q, bad), v);
        }
        if let Some(b) = &self.pre {
            v = b.splat().apply(&v);
        }
        let m = lanes_of(&v);
        for l in 0..V::L {
            for k in 0..3 {
                out[3 * l + k] = m[k][l];
            }
        }
    }

    /// Tool poses of `V::L` rows of `q` into `V::L` row-major 4×4 blocks of `out`:
    /// the operations of [`Chain::fk_unchecked`] in every lane.
    #[inline(always)]
    fn fk_lanes<V: Vector, const M: u8>(
        &self,
        q: &[f64],
        out: &mut [f64],
        bad: &mut V,
        stream: bool,
    ) {
        let mut f: Pose<V> = self.pre.unwrap_or(Pose::IDENTITY).splat();
        for i in 0..self.joint_count() {
            f = step_any::<M, V>(&f, &self.consts[i], joint_trig_lanes(self, i, q, bad));
        }
        let f = self.finish(&f);
        let (x, y, z, t) = (&f.x, &f.y, &f.z, &f.translation);
        let (zero, one) = (V::splat(0.0), V::splat(1.0));
        V::store_poses(
            &[x[0], y[0], z[0], t[0], x[1], y[1], z[1], t[1]],
            &[x[2], y[2], z[2], t[2], zero, zero, zero, one],
            out,
            stream,
        );
    }
}

/// What a batch computes per row: `OUT` output values, `V::L` rows at a time for a
/// model `M` (one of the `fk` module's model constants; rows of the full joint
/// vector, see [`Chain::with_joint_values`]; `bad` as in
/// `joint_trig_lanes`; `stream` as in [`Vector::store_poses`]), or one row.
pub(crate) trait RowKernel {
    const OUT: usize;
    fn lanes<V: Vector, const M: u8>(
        c: &Chain,
        q: &[f64],
        out: &mut [f64],
        bad: &mut V,
        stream: bool,
    );
    fn single(c: &Chain, q: &[f64], out: &mut [f64]);
}

/// [`Chain::position_batch`]'s rows.
pub(crate) struct Position;

impl RowKernel for Position {
    const OUT: usize = 3;
    #[inline(always)]
    fn lanes<V: Vector, const M: u8>(
        c: &Chain,
        q: &[f64],
        out: &mut [f64],
        bad: &mut V,
        _stream: bool,
    ) {
        c.position_lanes::<V, M>(q, out, bad)
    }
    #[inline(always)]
    fn single(c: &Chain, q: &[f64], out: &mut [f64]) {
        out.copy_from_slice(&c.position_full(q))
    }
}

/// [`Chain::fk_batch`]'s rows.
pub(crate) struct Fk;

impl RowKernel for Fk {
    const OUT: usize = 16;
    #[inline(always)]
    fn lanes<V: Vector, const M: u8>(
        c: &Chain,
        q: &[f64],
        out: &mut [f64],
        bad: &mut V,
        stream: bool,
    ) {
        c.fk_lanes::<V, M>(q, out, bad, stream)
    }
    #[inline(always)]
    fn single(c: &Chain, q: &[f64], out: &mut [f64]) {
        c.fk_full(q).write_row_major(out)
    }
}

/// The smallest whole output, in bytes, that a batch into a reused buffer writes with
/// non-temporal stores: smaller outputs stay in the cache for the caller to read
/// (the threshold's measurements: docs/performance.md).
pub(crate) const STREAM_MIN_BYTES: usize = 32 << 20;

/// How a batch writes its output; the values are the same either way.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Stores {
    /// A buffer the caller reuses (`out=`): non-temporal stores when the whole
    /// output is at least [`STREAM_MIN_BYTES`], normal stores below.
    Reused,
    /// An output just allocated, whose pages are not yet mapped: normal stores at
    /// every size. The page faults bring each page's zeroed lines into the cache,
    /// where normal stores then land, while non-temporal stores evict them: 10^6
    /// fresh `fk` rows streamed / normal 0.81-0.86 on 1 thread, 0.92-1.09 on 2 (as
    /// [`STREAM_MIN_BYTES`]).
    #[cfg_attr(not(feature = "python"), allow(dead_code))] // the bindings' outputs
    Fresh,
}

impl Stores {
    /// Whether the batches filling the whole output `out` use non-temporal stores.
    pub(crate) fn stream(self, out: &[f64]) -> bool {
        self == Stores::Reused && size_of_val(out) >= STREAM_MIN_BYTES
    }
}

/// A chain's batch of `R` rows as a [`VectorKernel`]; it records whether every
/// input value it read was finite ([`Batch::all_finite`]).
pub(crate) struct Batch<'a, R> {
    chain: &'a Chain,
    kind: PhantomData<R>,
    finite: Cell<bool>,
    stream: bool,
}

impl<'a, R: RowKernel> Batch<'a, R> {
    /// The batch with normal stores.
    pub(crate) fn new(chain: &'a Chain) -> Self {
        Batch {
            chain,
            kind: PhantomData,
            finite: Cell::new(true),
            stream: false,
        }
    }

    /// The batch with non-temporal stores where `stream` (see [`Stores::stream`]).
    pub(crate) fn streaming(chain: &'a Chain, stream: bool) -> Self {
        Batch {
            stream,
            ..Batch::new(chain)
        }
    }

    /// Whether every input value of the runs so far was finite.
    pub(crate) fn all_finite(&self) -> bool {
        self.finite.get()
    }
}

impl<R: RowKernel> VectorKernel for Batch<'_, R> {
    #[inline(always)]
    fn run<V: Vector>(&self, q: &[f64], out: &mut [f64]) {
        let c = self.chain;
        let s = self.stream;
        let finite = by_model!(c.model, M => by_groups::<V, M, R>(c, q, out, s));
        if s {
            fence_streams();
        }
        if !finite {
            self.finite.set(false);
        }
    }
}

/// Rows of `q` into rows of `out`: groups of `V::L` by [`RowKernel::lanes`], the
/// leftover rows by [`RowKernel::single`]. Returns whether every value of `q`
/// read was finite.
#[inline(always)]
fn by_groups<V: Vector, const M: u8, R: RowKernel>(
    c: &Chain,
    q: &[f64],
    out: &mut [f64],
    stream: bool,
) -> bool {
    let (n_in, n_out) = (c.joint_count(), R::OUT);
    let rows = (q.len() / n_in).min(out.len() / n_out);
    let full = rows / V::L * V::L;
    let mut bad = V::splat(0.0);
    // index loops: see `trig::sincos_lanes`
    let mut r = 0;
    while r < full {
        let (qi, oi) = (
            &q[r * n_in..(r + V::L) * n_in],
            &mut out[r * n_out..(r + V::L) * n_out],
        );
        R::lanes::<V, M>(c, qi, oi, &mut bad, stream);
        r += V::L;
    }
    for r in full..rows {
        R::single(
            c,
            &q[r * n_in..(r + 1) * n_in],
            &mut out[r * n_out..(r + 1) * n_out],
        );
    }
    let bad = lanes_of(&[bad])[0];
    bad[..V::L] == [0.0; MAX_LANES][..V::L]
        && first_non_finite(&q[full * n_in..rows * n_in]).is_none()
}

#[cfg(test)]
mod tests {
    use crate::simd::{run_vectors_with as run_with, Isa};
    use crate::{Chain, Pose};

    fn bits(v: &[f64]) -> Vec<u64> {
        v.iter().map(|x| x.to_bits()).collect()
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
            for isa in Isa::available() {
                let mut pos = vec![0.0; rows * 3];
                run_with(
                    isa,
                    &super::Batch::<super::Position>::new(arm),
                    &qs,
                    &mut pos,
                );
                let mut fk = vec![0.0; rows * 16];
                run_with(isa, &super::Batch::<super::Fk>::new(arm), &qs, &mut fk);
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

    /// The non-temporal stores of `fk` at every alignment of the output to the
    /// cache lines (8-byte offsets 0..8) and every width: each row equals the
    /// single call bit for bit, and the values around the output are untouched.
    #[test]
    fn streamed_poses_equal_single_calls_at_every_alignment() {
        let arm = Chain::paper_arm();
        let (n, rows) = (arm.dof(), 37);
        let qs: Vec<f64> = (0..rows * n)
            .map(|k| ((k * 7919) % 1000) as f64 * 0.006 - 2.0)
            .collect();
        for isa in Isa::available() {
            for off in 0..8 {
                let mut buf = vec![-7.0; rows * 16 + 16];
                let batch = super::Batch::<super::Fk> {
                    stream: true,
                    ..super::Batch::new(&arm)
                };
                run_with(isa, &batch, &qs, &mut buf[off..off + rows * 16]);
                assert!(buf[..off].iter().all(|&v| v == -7.0), "{isa:?} {off}");
                assert!(buf[off + rows * 16..].iter().all(|&v| v == -7.0));
                for (r, q) in qs.chunks_exact(n).enumerate() {
                    let mut m = [0.0; 16];
                    arm.fk_unchecked(q).write_row_major(&mut m);
                    let got = &buf[off + 16 * r..off + 16 * r + 16];
                    assert_eq!(bits(got), bits(&m), "{isa:?} offset {off} row {r}");
                }
            }
        }
    }

    /// Large reused outputs stream; fresh ones and small ones do not.
    #[test]
    fn large_reused_outputs_stream() {
        use super::Stores;
        let big = vec![0.0; super::STREAM_MIN_BYTES / 8];
        assert!(Stores::Reused.stream(&big));
        assert!(!Stores::Fresh.stream(&big));
        assert!(!Stores::Reused.stream(&big[1..]));
    }

    /// The finiteness each kernel folds into its loads: any NaN or infinity, in a
    /// full group of lanes or in the leftover rows, at any width, is seen.
    #[test]
    fn every_width_sees_every_non_finite_value() {
        let arm = Chain::paper_arm();
        let (n, rows) = (arm.dof(), 37);
        for isa in Isa::available() {
            for k in [
                None,
                Some(0),
                Some(17),
                Some(5 * 33 + 4),
                Some(rows * n - 1),
            ] {
                for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                    let mut qs = vec![0.25; rows * n];
                    if let Some(k) = k {
                        qs[k] = bad;
                    }
                    let pos = super::Batch::<super::Position>::new(&arm);
                    run_with(isa, &pos, &qs, &mut vec![0.0; rows * 3]);
                    let fk = super::Batch::<super::Fk>::new(&arm);
                    run_with(isa, &fk, &qs, &mut vec![0.0; rows * 16]);
                    assert_eq!(pos.all_finite(), k.is_none(), "{isa:?} {k:?}");
                    assert_eq!(fk.all_finite(), k.is_none(), "{isa:?} {k:?}");
                }
            }
        }
    }
}
