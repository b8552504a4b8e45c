//! Random joint samples of the maps: the sampling rules, the product design of tails and arcs, and the bounds of sampled tool points.

use crate::error::{Error, Result};
use crate::kin::by_model;
use crate::kin::{joint_trig, step_model, Pose};
use crate::math::{box_include, box_union, Bounds, SplitMix64, EMPTY_BOX};
use crate::model::{Chain, JointKind, Model};
use crate::simd::LaneKernel;
use crate::workspace::free::FreeLocal;
use crate::workspace::manipulability::{lanes_at, manipulability_rows};
use crate::workspace::reach::Local;
use crate::workspace::voxel::VoxelIndex;
use crate::workspace::Grid;

/// Samples per parallel work item of the sample paths. Every sample comes from its
/// index alone ([`sample_config`]), so a map depends on neither this, the chunking
/// nor the thread count.
pub const SAMPLE_BLOCK: usize = 4096;

/// Checks that every joint of `chain` has a finite range to sample
/// ([`Chain::joint_range`]: revolute joints with an infinite limit take one turn).
///
/// # Errors
/// The first prismatic joint with an infinite limit.
pub fn check_sampling(chain: &Chain) -> Result<()> {
    check_uncoupled(chain, "sampling the joint box")?;
    for (i, (lo, hi)) in chain.lower().iter().zip(chain.upper()).enumerate() {
        if chain.joint_range(i).is_none() {
            return Err(Error::OutOfRange {
                name: "arm",
                message: format!(
                    "joint {i} is prismatic with limits [{lo}, {hi}]; sampling the joint box \
                     needs finite limits"
                ),
            });
        }
    }
    Ok(())
}

/// Refuses a chain with coupled (mimic) joints for `what`: the sample streams
/// move joint 1 as a rigid motion of the rest of the chain and evaluate the
/// joints one by one, which a joint following another breaks.
pub(crate) fn check_uncoupled(chain: &Chain, what: &str) -> Result<()> {
    if chain.has_coupling() {
        return Err(Error::OutOfRange {
            name: "arm",
            message: format!(
                "{what} does not take an arm with mimic joints yet ({} independent of {} \
                 joints); use a joint grid (step= instead of samples=), or arm.position \
                 on your own samples",
                chain.dof(),
                chain.joint_count()
            ),
        });
    }
    Ok(())
}

/// The ranges of [`Chain::joint_range`] as `(lower, upper)` vectors; every joint
/// must have one ([`check_sampling`]).
fn sample_ranges(chain: &Chain) -> (Vec<f64>, Vec<f64>) {
    (0..chain.dof())
        .map(|i| chain.joint_range(i).unwrap_or((f64::NAN, f64::NAN)))
        .unzip()
}

/// SplitMix64's increment (Steele, Lea & Flood 2014; [`SplitMix64`]).
const GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;
/// The bits of 1.0: `from_bits(ONE_BITS | m) - 1` is `m · 2^-52` for 52-bit `m`.
const ONE_BITS: u64 = 0x3FF0_0000_0000_0000;
/// Rows generated and evaluated together: buffers of a few KiB, in L1 cache.
pub(crate) const SAMPLE_CHUNK: usize = 256;
// The buffers are evaluated by `Chain::position_batch` on the calling thread.
const _: () = assert!(SAMPLE_CHUNK < crate::par::MIN_PARALLEL_ROWS);

/// Samples per tail ([`SampleStream`]) when joint 1 has a range to spread them
/// over: a power of two that divides [`SAMPLE_BLOCK`].
pub const SAMPLE_ARC: usize = 32;
const _: () = assert!(SAMPLE_ARC.is_power_of_two() && SAMPLE_BLOCK.is_multiple_of(SAMPLE_ARC));

/// The random joint-box samples of a seed ([`sample_config`]): a product of
/// stratified values of joint 1 and independent draws of the other joints.
///
/// The samples come in *tails* of `P` consecutive indices ([`SampleStream::arc`]:
/// [`SAMPLE_ARC`], or 1 when joint 1's range is a single value): sample `i` is
/// value `k = i mod P` of joint 1 in tail `t = ⌊i / P⌋`. Tail `t` draws `n` values
/// `u_0 … u_{n−1}`, each uniform in `[0, 1)` (52 random bits) from draw `t·n + j` of
/// one SplitMix64 sequence (the mix of the state `key + (t·n + j + 1)·γ`, `key` the
/// first output of SplitMix64 seeded with `seed`). Joint `j ≥ 2` (1-based) of every
/// sample of the tail is `lo_j + (hi_j − lo_j)·u_{j−1}` (at most `hi_j`); joint 1 of
/// sample `k` is `lo_1 + (k + u_0)·h` (at most `hi_1`) with `h = (hi_1 − lo_1) / P`:
/// one uniform value in each of `P` equal strata of its range, in increasing order,
/// jittered by the same `u_0` (different in every tail). Every sample is thus
/// uniform over the joint box, any `P` aligned consecutive samples share joints
/// `2 … n`, and their joint-1 values are stratified.
///
/// Why: joint 1 moves the rest of the chain rigidly, so the tool point of the
/// whole tail, expressed after joint 1, is computed once and the `P` samples cost
/// one rigid transform each ([`TailPoints`]); the position Jacobian only rotates
/// with joint 1, so the manipulability too is computed once per tail. Every sample
/// comes from its index alone, so any range of samples is generated directly, in
/// parallel, and vectorised (the draws are a counter hashed; no state runs from one
/// tail to the next).
pub(crate) struct SampleStream {
    pub(crate) key: u64,
    pub(crate) n: usize,
    pub(crate) arc: usize,
    /// Joint 1's lower and upper value and stratum width `h`.
    pub(crate) lo1: f64,
    pub(crate) hi1: f64,
    pub(crate) h1: f64,
    /// Per tail row `(u_0, q_2 … q_n)`: `lo`, `hi − lo` and `hi` of every value
    /// (`0, 1, 1` for `u_0`), repeated for [`SAMPLE_CHUNK`] rows.
    pub(crate) lo: Vec<f64>,
    pub(crate) span: Vec<f64>,
    pub(crate) hi: Vec<f64>,
}

impl SampleStream {
    /// The stream of `seed` over the joint box of `chain`; every joint must have a
    /// finite range ([`check_sampling`]).
    pub(crate) fn new(chain: &Chain, seed: u64) -> SampleStream {
        Self::with_arc(chain, seed, SAMPLE_ARC)
    }

    /// [`SampleStream::new`] with `arc` samples per tail (a power of two dividing
    /// [`SAMPLE_BLOCK`]) when joint 1 has a range; `arc = 1` is independent
    /// uniform samples.
    pub(crate) fn with_arc(chain: &Chain, seed: u64, arc: usize) -> SampleStream {
        let (mut lo, mut hi) = sample_ranges(chain);
        let n = chain.dof();
        let (lo1, hi1) = (lo[0], hi[0]);
        let arc = if hi1 > lo1 { arc } else { 1 };
        (lo[0], hi[0]) = (0.0, 1.0);
        let rep =
            |v: &[f64]| -> Vec<f64> { v.iter().copied().cycle().take(SAMPLE_CHUNK * n).collect() };
        let span: Vec<f64> = lo.iter().zip(&hi).map(|(a, b)| b - a).collect();
        SampleStream {
            key: SplitMix64(seed).next_u64(),
            n,
            arc,
            lo1,
            hi1,
            h1: (hi1 - lo1) / arc as f64,
            lo: rep(&lo),
            span: rep(&span),
            hi: rep(&hi),
        }
    }

    /// Tail rows `(u_0, q_2 … q_n)` of tails `first .. first + out.len() / n`.
    pub(crate) fn fill_tails(&self, first: usize, out: &mut [f64]) {
        let n = self.n;
        for (c, rows) in out.chunks_mut(SAMPLE_CHUNK * n).enumerate() {
            let first = first.wrapping_add(c * SAMPLE_CHUNK);
            crate::simd::run(&FillDraws(self, first), &[], rows);
        }
    }

    /// Joint 1 of sample `k` of a tail with jitter `u`: `lo_1 + (k + u)·h`, at
    /// most `hi_1`.
    #[inline(always)]
    pub(crate) fn q1(&self, k: usize, u: f64) -> f64 {
        let v = self.lo1 + (k as f64 + u) * self.h1;
        if v > self.hi1 {
            self.hi1
        } else {
            v
        }
    }

    /// Samples `first .. first + out.len() / n` into `out`, row-major.
    pub(crate) fn fill(&self, first: usize, out: &mut [f64]) {
        let (n, p) = (self.n, self.arc);
        let rows = out.len() / n;
        if rows == 0 {
            return;
        }
        let t0 = first / p;
        let tails = (first + rows - 1) / p + 1 - t0;
        let mut tail = vec![0.0; tails.min(SAMPLE_CHUNK) * n];
        for (r, q) in out.chunks_exact_mut(n).enumerate() {
            let (t, k) = ((first + r) / p, (first + r) % p);
            let c = (t - t0) % SAMPLE_CHUNK;
            if r == 0 || (k == 0 && c == 0) {
                let m = (t0 + tails - t).min(SAMPLE_CHUNK);
                self.fill_tails(t, &mut tail[..m * n]);
            }
            let row = &tail[c * n..(c + 1) * n];
            q.copy_from_slice(row);
            q[0] = self.q1(k, row[0]);
        }
    }
}

/// [`SampleStream::fill_tails`] of at most [`SAMPLE_CHUNK`] rows from tail `.1` on:
/// one flat loop over the draws, vectorised at the width [`crate::simd::run`] picks.
pub(crate) struct FillDraws<'a>(pub(crate) &'a SampleStream, pub(crate) usize);

impl LaneKernel for FillDraws<'_> {
    #[inline(always)]
    fn run<const L: usize>(&self, _: &[f64], out: &mut [f64]) {
        let s = self.0;
        let k0 = (self.1 as u64).wrapping_mul(s.n as u64);
        let mut g = SplitMix64(s.key.wrapping_add(k0.wrapping_mul(GAMMA)));
        // Index loop over equal-length slices, no iterator adapters: see
        // `trig::sincos_lanes`.
        let len = out.len().min(s.lo.len());
        let (out, lo, span, hi) = (&mut out[..len], &s.lo[..len], &s.span[..len], &s.hi[..len]);
        for k in 0..len {
            let u = f64::from_bits(ONE_BITS | (g.next_u64() >> 12)) - 1.0;
            let v = lo[k] + span[k] * u;
            // `min` without its NaN rule (`v` is finite): one instruction.
            out[k] = if v > hi[k] { hi[k] } else { v };
        }
    }
}

/// The tool points of the samples of a [`SampleStream`] as `M_k · v_t`: a table of
/// the `P` poses `M_k` (the base and joint 1 at `lo_1 + k·h`, before joint 1's
/// constant part that follows its motion) and, per tail, the point `v_t` (joint 1's
/// motion by `u_0·h`, its constant part and joints `2 … n`), computed by `tail`, the
/// chain with the base and the part of joint 1 before its motion removed, at
/// `(u_0·h, q_2 … q_n)`.
///
/// Joint `i`'s motion (about or along z of its evaluation basis: `Rz(θ+q)` or
/// `Tz(d+q)`) composes, `Rz(θ+a+b) = Rz(θ+a)·Rz(b)` and `Tz(d+a+b) = Tz(d+a)·Tz(b)`,
/// and commutes with `Rz(θ)`/`Tz(d)`, so `M_k · v_t` is the tool point of the
/// sample up to rounding. The Jacobian of the chain at the sample is that of `tail`
/// mapped by the rigid `M_k`, so its Gram determinant (the squared manipulability)
/// is `tail`'s, the same for every `k`.
pub(crate) struct TailPoints {
    pub(crate) stream: SampleStream,
    pub(crate) tail: Chain,
    pub(crate) poses: Vec<Pose>,
    /// `poses` as 12 arrays (the columns `x`, `y`, `z` and the translation, 3
    /// components each) for [`ArcIndex`].
    pub(crate) soa: [Vec<f64>; 12],
}

/// The joint values of one tail's samples ([`SampleStream`]): joint 1's jitter
/// `u0` and joints `2 … n` (`rest`), shared by the tail's samples.
#[derive(Debug, Clone, Copy)]
pub(crate) struct TailRow<'a> {
    pub(crate) u0: f64,
    pub(crate) rest: &'a [f64],
}

/// What [`TailPoints::count_free`] needs to check a tail's samples: the tail's
/// joints, a configuration buffer (`n`) and the work item's filter.
pub(crate) struct Keep<'a, 'b> {
    pub(crate) tail: TailRow<'a>,
    pub(crate) q: &'a mut [f64],
    pub(crate) free: &'a mut FreeLocal<'b>,
}

/// Per-thread buffers of [`TailPoints::for_block`] (a few KiB).
pub(crate) struct TailScratch {
    pub(crate) q: Vec<f64>,
    /// Joint 1's jitter `u0` of every tail row.
    pub(crate) u: Vec<f64>,
    pub(crate) v: Vec<f64>,
    pub(crate) det: Vec<f64>,
    pub(crate) rows: Vec<f64>,
}

impl TailPoints {
    /// The tail points of the stream `seed` of `chain` (finite ranges, see
    /// [`check_sampling`]).
    pub(crate) fn new(chain: &Chain, seed: u64) -> TailPoints {
        Self::with_stream(chain, SampleStream::new(chain, seed))
    }

    pub(crate) fn with_stream(chain: &Chain, stream: SampleStream) -> TailPoints {
        let mut tail = chain
            .with_base(Pose::IDENTITY)
            .expect("the identity is a rigid transform");
        let j1 = chain.consts[0];
        let mut pre = j1;
        let t = &mut tail.consts[0];
        (t.theta, t.d, t.st, t.ct) = (0.0, 0.0, 0.0, 1.0);
        match chain.model {
            Model::DhStandard => (pre.a, pre.ca, pre.sa) = (0.0, 1.0, 0.0),
            Model::DhModified => (t.a, t.ca, t.sa) = (0.0, 1.0, 0.0),
            Model::General => t.k = Pose::IDENTITY,
        }
        let base = chain.base();
        let poses = (0..stream.arc)
            .map(|k| {
                let trig = joint_trig(&j1, stream.lo1 + k as f64 * stream.h1);
                by_model!(chain.model, M => step_model::<M>(&base, &pre, trig))
            })
            .collect::<Vec<Pose>>();
        let soa = std::array::from_fn(|e| {
            let (col, c) = (e / 3, e % 3);
            poses
                .iter()
                .map(|f| [f.x, f.y, f.z, f.translation][col][c])
                .collect()
        });
        TailPoints {
            stream,
            tail,
            poses,
            soa,
        }
    }

    /// Empty buffers for [`TailPoints::for_block`] (`manip`: with the Gram
    /// determinants).
    pub(crate) fn scratch(&self, manip: bool) -> TailScratch {
        let n = self.stream.n;
        let m = if manip { SAMPLE_CHUNK } else { 0 };
        TailScratch {
            q: vec![0.0; SAMPLE_CHUNK * n],
            u: vec![0.0; SAMPLE_CHUNK],
            v: vec![0.0; 3 * SAMPLE_CHUNK],
            det: vec![0.0; m],
            rows: vec![0.0; m * (n + 3)],
        }
    }

    /// Calls `f(ks, v, det, tail)` for the samples of block `block` (indices
    /// `block · SAMPLE_BLOCK ..`) that fall in `[start, end)`, one tail at a time:
    /// its point `v` and the range `ks` of the values `k` of its samples in the
    /// range (the sample is `M_k · v`), with the squared manipulability `det`
    /// ([`Gram::det`]) when `s` has room for it (else 0), and the tail's joints.
    pub(crate) fn for_block<F>(
        &self,
        block: usize,
        (start, end): (usize, usize),
        s: &mut TailScratch,
        mut f: F,
    ) where
        F: FnMut(std::ops::Range<usize>, &[f64; 3], f64, TailRow<'_>),
    {
        let (n, p) = (self.stream.n, self.stream.arc);
        let a = (block * SAMPLE_BLOCK).max(start);
        let b = ((block + 1) * SAMPLE_BLOCK).min(end);
        if a >= b {
            return;
        }
        let (t0, t1) = (a / p, (b - 1) / p + 1);
        let manip = !s.det.is_empty();
        let mut t = t0;
        while t < t1 {
            let m = (t1 - t).min(SAMPLE_CHUNK);
            let (q, v) = (&mut s.q[..m * n], &mut s.v[..3 * m]);
            self.stream.fill_tails(t, q);
            for (row, u) in q.chunks_exact_mut(n).zip(s.u.iter_mut()) {
                *u = row[0];
                row[0] *= self.stream.h1;
            }
            self.tail.position_batch(q, v);
            if manip {
                manipulability_rows(&self.tail, q, v, &mut s.rows, &mut s.det[..m]);
            }
            for r in 0..m {
                let first = (t + r) * p;
                let (ka, kb) = (a.max(first) - first, b.min(first + p) - first);
                let det = if manip { s.det[r] } else { 0.0 };
                let tail = TailRow {
                    u0: s.u[r],
                    rest: &q[r * n + 1..(r + 1) * n],
                };
                f(ka..kb, &[v[3 * r], v[3 * r + 1], v[3 * r + 2]], det, tail);
            }
            t += m;
        }
    }
}

impl TailPoints {
    /// Counts the samples `M_k · v`, `k` in `ks`, of one tail into `local`, with
    /// squared manipulability `w` if any, through `buf` (one more than the samples).
    pub(crate) fn count(
        &self,
        ks: std::ops::Range<usize>,
        v: &[f64; 3],
        w: Option<f64>,
        index: VoxelIndex<'_>,
        local: &mut Local,
        buf: &mut [f64],
    ) {
        let idx = self.indices(ks, v, index, local, buf);
        match w {
            Some(w) => idx
                .iter()
                .for_each(|&i| local.add_inside(small_uint(i), Some(w))),
            None => idx
                .iter()
                .for_each(|&i| local.add_inside(small_uint(i), None)),
        }
    }

    /// [`TailPoints::count`] of the samples at which `keep.free` finds the arm
    /// collision-free (the configurations of [`sample_config`]).
    #[allow(clippy::too_many_arguments)] // count's arguments and the filter
    pub(crate) fn count_free(
        &self,
        ks: std::ops::Range<usize>,
        v: &[f64; 3],
        w: Option<f64>,
        index: VoxelIndex<'_>,
        local: &mut Local,
        buf: &mut [f64],
        keep: Keep<'_, '_>,
    ) {
        let first = ks.start;
        let idx = self.indices(ks, v, index, local, buf);
        let q = keep.q;
        q[1..].copy_from_slice(keep.tail.rest);
        for (c, &i) in idx.iter().enumerate() {
            q[0] = self.stream.q1(first + c, keep.tail.u0);
            if keep.free.free(q) {
                local.add_inside(small_uint(i), w);
            }
        }
    }

    /// The voxel indices of the samples `M_k · v`, `k` in `ks`, in `buf`
    /// (one more than the samples), the points outside the box counted in
    /// `local`.
    fn indices<'b>(
        &self,
        ks: std::ops::Range<usize>,
        v: &[f64; 3],
        index: VoxelIndex<'_>,
        local: &mut Local,
        buf: &'b mut [f64],
    ) -> &'b [f64] {
        let len = ks.len();
        let out = &mut buf[..len + 1];
        let kernel = ArcIndex {
            soa: &self.soa,
            first: ks.start,
            v: *v,
            index,
        };
        crate::simd::run(&kernel, &[], out);
        let (idx, outside) = out.split_at(len);
        local.outside += outside[0] as u64;
        idx
    }
}

/// `x as usize` for an integer `0 <= x < 2^52`: the bits of `x + 2^52` minus those
/// of `2^52` (an add and a subtract, where `as` also handles the cases it rules
/// out).
#[inline(always)]
pub(crate) fn small_uint(x: f64) -> usize {
    const TWO52: f64 = (1u64 << 52) as f64;
    ((x + TWO52).to_bits() - TWO52.to_bits()) as usize
}

/// Voxel indices ([`VoxelIndex`]) of the samples `M_k · v`, `k = first ..`, of one
/// tail ([`TailPoints`]): `len` indices, then the number of points outside the
/// box. The point is [`Pose::apply`]'s expression, so the same bits at every width.
struct ArcIndex<'a> {
    pub(crate) soa: &'a [Vec<f64>; 12],
    pub(crate) first: usize,
    pub(crate) v: [f64; 3],
    pub(crate) index: VoxelIndex<'a>,
}

impl ArcIndex<'_> {
    /// Samples `k .. k + L` into `idx` (`L`), their points outside added to `out`.
    #[inline(always)]
    #[allow(clippy::needless_range_loop)]
    pub(crate) fn lanes<const L: usize>(&self, k: usize, idx: &mut [f64], out: &mut [f64; L]) {
        let (t, v) = (self.soa, self.v);
        // Index loops, no closures: see `trig::sincos_lanes`.
        let mut p = [[0.0; L]; 3];
        for c in 0..3 {
            let x = lanes_at::<L>(&t[c], k);
            let y = lanes_at::<L>(&t[3 + c], k);
            let z = lanes_at::<L>(&t[6 + c], k);
            let o = lanes_at::<L>(&t[9 + c], k);
            for l in 0..L {
                p[c][l] = x[l] * v[0] + y[l] * v[1] + z[l] * v[2] + o[l];
            }
        }
        let (i, inside) = self.index.soa(&p);
        idx[..L].copy_from_slice(&i);
        for l in 0..L {
            out[l] += 1.0 - inside[l];
        }
    }
}

impl LaneKernel for ArcIndex<'_> {
    #[inline(always)]
    fn run<const L: usize>(&self, _: &[f64], out: &mut [f64]) {
        let len = out.len() - 1;
        let full = len / L * L;
        let (mut wide, mut one) = ([0.0; L], [0.0; 1]);
        for c in (0..full).step_by(L) {
            self.lanes::<L>(self.first + c, &mut out[c..c + L], &mut wide);
        }
        for c in full..len {
            self.lanes::<1>(self.first + c, &mut out[c..=c], &mut one);
        }
        out[len] = one[0] + wide.iter().sum::<f64>();
    }
}

/// Calls `f(first, rows)` for the samples of block `block` (indices `block ·
/// SAMPLE_BLOCK ..`) that fall in `[start, end)`, in row-major buffers of at most
/// [`SAMPLE_CHUNK`] rows starting at sample `first`.
fn for_block_chunks<F: FnMut(usize, &[f64])>(
    stream: &SampleStream,
    block: usize,
    start: usize,
    end: usize,
    mut f: F,
) {
    let n = stream.n;
    let a = (block * SAMPLE_BLOCK).max(start);
    let b = ((block + 1) * SAMPLE_BLOCK).min(end);
    let mut q = vec![0.0; SAMPLE_CHUNK * n];
    let mut i = a;
    while i < b {
        let k = (b - i).min(SAMPLE_CHUNK);
        stream.fill(i, &mut q[..k * n]);
        f(i, &q[..k * n]);
        i += k;
    }
}

/// Calls `f(q)` for the samples of block `block` that fall in `[start, end)`.
pub(crate) fn for_block_samples<F: FnMut(&[f64])>(
    chain: &Chain,
    seed: u64,
    block: usize,
    start: usize,
    end: usize,
    q: &mut [f64],
    mut f: F,
) {
    let stream = SampleStream::new(chain, seed);
    let n = chain.dof();
    for_block_chunks(&stream, block, start, end, |_, rows| {
        for r in rows.chunks_exact(n) {
            q.copy_from_slice(r);
            f(q);
        }
    });
}

/// Random sample `index` of the joint box of `chain` (stream `seed`): each joint
/// uniform in `[lower, upper]`, joint 1 stratified and joints 2 … n shared within
/// each tail of [`SAMPLE_ARC`] consecutive samples (see [`SampleStream`] for the
/// exact scheme). Deterministic: the same for any chunking, computed from the
/// index alone in O(1) (see [`sample_configs_into`]).
///
/// # Examples
/// ```
/// use arm5dof::{workspace::sampling::{sample_config, SAMPLE_ARC}, Chain};
/// let arm = Chain::paper_arm();
/// let q = sample_config(&arm, 0, 5000);
/// assert!(arm.within_limits(&q, 0.0));
/// // The next sample of the same tail: joint 1 one stratum on, the others equal.
/// let r = sample_config(&arm, 0, 5001);
/// assert_eq!(5000 / SAMPLE_ARC, 5001 / SAMPLE_ARC);
/// assert!(r[0] > q[0] && r[1..] == q[1..]);
/// ```
pub fn sample_config(chain: &Chain, seed: u64, index: usize) -> Vec<f64> {
    let mut q = vec![0.0; chain.dof()];
    SampleStream::new(chain, seed).fill(index, &mut q);
    q
}

/// Random samples `start .. start + out.len() / n` of stream `seed` into `out`
/// (row-major), the samples [`sample_config`] gives one at a time. Parallel.
///
/// # Panics
/// If the chain has an infinite limit (checked by [`check_sampling`]).
pub fn sample_configs_into(chain: &Chain, seed: u64, start: usize, out: &mut [f64]) {
    let stream = SampleStream::new(chain, seed);
    let n = chain.dof();
    if n == 0 {
        return;
    }
    crate::par::for_each_chunk_mut(out, SAMPLE_BLOCK * n, |at, rows| {
        stream.fill(start + at / n, rows)
    });
}

/// A box that contains the tool position of every configuration in the joint box
/// of `chain` (all limits finite), without sampling: the bound of a grid of about
/// `grid_configs` configurations over the joint box ([`Grid::bounds_estimate`],
/// upper limits included), widened by how far the tool can move between a
/// configuration and its nearest grid point.
///
/// Changing revolute joint `j` by `δ` moves the tool along an arc of radius at
/// most its distance to the joint axis, itself at most [`Chain::reach_from`]`(j)`
/// (the translations from joint `j` to the tool) wherever the other joints are;
/// changing a prismatic joint by `δ` moves it by `|δ|`. Going from the nearest
/// grid point (`|δ_j| <= h_j / 2`) to any configuration one joint at a time stays
/// in the joint box, so the tool stays within `Σ_j (h_j / 2)·(reach_from(j) or 1)`
/// of the grid point's position.
///
/// A chain with more joints than a grid of two values per joint allows
/// (`2^n > grid_configs`) gets the cube of half-side `reach_from(0)` about the
/// base origin instead: the tool is within the chain's translations of the base.
/// Either way the cost is at most about `grid_configs` evaluations.
///
/// # Errors
/// An infinite limit.
pub fn joint_box_bounds(chain: &Chain, grid_configs: usize) -> Result<([f64; 3], [f64; 3])> {
    check_sampling(chain)?;
    let n = chain.dof();
    let (lo, hi) = sample_ranges(chain);
    let reach = chain.reach_from(0);
    if n >= usize::BITS as usize || (1usize << n) > grid_configs.max(2) {
        let r = reach * (1.0 + 1e-9) + 1e-9;
        let o = chain.base().translation;
        return Ok((
            [o[0] - r, o[1] - r, o[2] - r],
            [o[0] + r, o[1] + r, o[2] + r],
        ));
    }
    let per = ((grid_configs.max(2) as f64).powf(1.0 / n as f64).floor() as usize).max(2);
    let mut steps = Vec::with_capacity(n);
    let mut margin = 0.0;
    for k in 0..n {
        let span = hi[k] - lo[k];
        let h = if span > 0.0 {
            span / (per - 1) as f64
        } else {
            1.0
        };
        steps.push(h);
        if span > 0.0 {
            let lever = match chain.joint_kinds()[k] {
                JointKind::Revolute => chain.reach_from(k),
                JointKind::Prismatic => 1.0,
            };
            margin += 0.5 * h * lever;
        }
    }
    let grid = Grid::new(chain, &steps, true)?;
    let (mut a, mut b) = grid.bounds_estimate();
    // A little extra for the rounding of the grid's own points.
    let pad = margin * (1.0 + 1e-9) + 1e-9 * (1.0 + reach);
    for c in 0..3 {
        a[c] -= pad;
        b[c] += pad;
    }
    Ok((a, b))
}

/// Exact bounds of the tool positions of samples `start .. end` (a pass that
/// evaluates them without storing them).
pub fn sample_bounds(chain: &Chain, seed: u64, start: usize, end: usize) -> Bounds {
    let points = TailPoints::new(chain, seed);
    let b0 = start / SAMPLE_BLOCK;
    let b1 = end.div_ceil(SAMPLE_BLOCK);
    crate::par::reduce(
        b1.saturating_sub(b0),
        || points.scratch(false),
        |s, i| {
            let mut bounds = EMPTY_BOX;
            points.for_block(b0 + i, (start, end), s, |ks, v, _, _| {
                for f in &points.poses[ks] {
                    bounds = box_include(bounds, &f.apply(v));
                }
            });
            bounds
        },
        || EMPTY_BOX,
        box_union,
    )
}
