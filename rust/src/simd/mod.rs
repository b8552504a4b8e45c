//! Run-time choice of the vector width for batch kernels.
//!
//! A [`LaneKernel`] is written once, generic over the number of lanes `L` (the
//! configurations evaluated together, stored as structure-of-arrays `[f64; L]`),
//! in plain Rust that the compiler vectorises. [`run`] instantiates it inside a
//! function compiled for AVX-512 (8 lanes) or AVX2 (4 lanes) when the CPU has it,
//! else for the build's baseline (2 lanes; SSE2 on x86-64), so one wheel serves
//! every x86-64 machine without `target-cpu=native`. The kernels only use IEEE adds,
//! multiplies and bit operations (the compiler never fuses them into FMAs), so each
//! lane gives bit for bit what the scalar path gives, at every width.
//!
//! A [`VectorKernel`] (the `position` and `fk` batches) is written over a
//! [`Vector`] instead, whose operations are explicit AVX-512 or AVX2 intrinsics
//! ([`run_vectors`] dispatches the same way): the compiler's vectoriser split the
//! `[f64; L]` lanes of those kernels into 2- and 4-wide pieces.

pub(crate) mod trig;

use crate::math::Lanes;
use trig::TrigReal;

/// A batch kernel over chunks of rows, generic over the lane count.
pub(crate) trait LaneKernel {
    /// Processes the rows of `input` into `output`, `L` rows at a time.
    fn run<const L: usize>(&self, input: &[f64], output: &mut [f64]);
}

/// The instruction set chosen for this CPU.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Isa {
    #[cfg(target_arch = "x86_64")]
    Avx512,
    #[cfg(target_arch = "x86_64")]
    Avx2,
    Baseline,
}

impl Isa {
    /// The widest instruction set the running CPU supports (cached by `std`).
    #[inline]
    pub(crate) fn detect() -> Isa {
        #[cfg(target_arch = "x86_64")]
        {
            if std::is_x86_feature_detected!("avx512f") {
                return Isa::Avx512;
            }
            if std::is_x86_feature_detected!("avx2") {
                return Isa::Avx2;
            }
        }
        Isa::Baseline
    }
}

#[cfg(test)]
impl Isa {
    /// Every instruction set the running CPU supports, the baseline first: the
    /// widths the bit-for-bit tests compare.
    pub(crate) fn available() -> Vec<Isa> {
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
}

/// Runs `k` on one chunk with the widest instruction set the CPU supports.
#[inline]
pub(crate) fn run<K: LaneKernel>(k: &K, input: &[f64], output: &mut [f64]) {
    run_with(Isa::detect(), k, input, output)
}

/// Runs `k` with `isa`, or with the baseline when the running CPU lacks `isa`.
#[inline]
pub(crate) fn run_with<K: LaneKernel>(isa: Isa, k: &K, input: &[f64], output: &mut [f64]) {
    match isa {
        // SAFETY: the guard confirms the feature on this CPU, the one requirement
        // of calling a `#[target_feature]` function (`std` caches the answer, so
        // the guard is an atomic load). What it buys, measured on 2^18 paper-arm
        // configurations on one thread of the shared 2-core machine, when the
        // position and fk batches ran here (they are `VectorKernel`s now): position
        // 10.7–12.8 M/s with AVX-512 and 8.5–8.9 with AVX2 against 4.4–4.8
        // baseline, fk 7.9–12.6 and 4.6–4.8 against 2.0–3.6. Every function the lane code calls
        // must inline into these (no iterator adapters or closures: see
        // `trig::sincos_lanes`), or it runs without the feature.
        #[cfg(target_arch = "x86_64")]
        Isa::Avx512 if std::is_x86_feature_detected!("avx512f") => unsafe {
            run_avx512(k, input, output)
        },
        // SAFETY: as above, for AVX2.
        #[cfg(target_arch = "x86_64")]
        Isa::Avx2 if std::is_x86_feature_detected!("avx2") => unsafe { run_avx2(k, input, output) },
        _ => k.run::<2>(input, output),
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn run_avx512<K: LaneKernel>(k: &K, input: &[f64], output: &mut [f64]) {
    k.run::<8>(input, output)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn run_avx2<K: LaneKernel>(k: &K, input: &[f64], output: &mut [f64]) {
    k.run::<4>(input, output)
}

/// The most lanes a [`Vector`] has (AVX-512's 8): the size of the scratch arrays
/// that lanes are gathered into and stored from.
pub(crate) const MAX_LANES: usize = 8;

/// `L` configurations' values as one machine vector: what a [`VectorKernel`] is
/// written over. [`Lanes<2>`] is the portable one; `F64x8` and `F64x4` hold an
/// AVX-512 or AVX2 register.
///
/// Why not [`Lanes`] at every width: LLVM's SLP vectoriser rebuilds vectors from
/// the `[f64; L]` lanes' scalar operations and split them (disassembly of the fat
/// LTO wheel, the paper-arm batch kernels: in the AVX-512 `fk` lane loop 130 `zmm`
/// against 102 `ymm` and 16 `xmm` operations with 96 stack moves; on the AVX2 path
/// callgrind counted 25.2M `xmm` against 2.2M `ymm` operations in `position`).
/// Each operation here is one intrinsic on the whole register.
pub(crate) trait Vector: TrigReal {
    /// The number of lanes.
    const L: usize;
    /// The vector of `a[..L]`.
    fn load(a: &[f64; MAX_LANES]) -> Self;
    /// Writes the lanes to `a[..L]`.
    fn store(self, a: &mut [f64; MAX_LANES]);

    /// Writes lane `l` of `v[k]` to `out[stride · l + k]` for every lane `l` and
    /// `k < 8`: eight values of each of `L` rows.
    ///
    /// # Panics
    /// If `out` is shorter than `stride · (L − 1) + 8`.
    #[allow(clippy::needless_range_loop)] // index loops: see `trig::sincos_lanes`
    #[inline(always)]
    fn store_rows8(v: &[Self; 8], out: &mut [f64], stride: usize) {
        let mut m = [[0.0; MAX_LANES]; 8];
        for k in 0..8 {
            v[k].store(&mut m[k]);
        }
        for l in 0..Self::L {
            let o = &mut out[stride * l..stride * l + 8];
            for k in 0..8 {
                o[k] = m[k][l];
            }
        }
    }

    /// Writes `L` row-major poses (16 values a row) to `out[..16 · L]`: values
    /// 0..8 of row `l` from lane `l` of `lo`, values 8..16 from `hi`. With
    /// `stream`, the vectors that have them use non-temporal stores (for outputs
    /// too large to be read back from the cache), and the caller runs
    /// [`fence_streams`] before the output is handed on. The values are the same.
    ///
    /// # Panics
    /// If `out` is shorter than `16 · L`.
    #[inline(always)]
    fn store_poses(lo: &[Self; 8], hi: &[Self; 8], out: &mut [f64], stream: bool) {
        let _ = stream;
        Self::store_rows8(lo, out, 16);
        Self::store_rows8(hi, &mut out[8..], 16);
    }
}

/// Orders the non-temporal stores of [`Vector::store_poses`] before the stores
/// that follow (the chunk's hand-back to the thread that reads it).
#[inline]
pub(crate) fn fence_streams() {
    // SAFETY: SFENCE is part of SSE, in every x86-64 CPU; it only orders stores.
    #[cfg(target_arch = "x86_64")]
    unsafe {
        std::arch::x86_64::_mm_sfence()
    }
}

#[allow(clippy::needless_range_loop)] // index loops: see `trig::sincos_lanes`
impl<const L: usize> TrigReal for Lanes<L> {
    #[inline(always)]
    fn quadrant(s: Self, c: Self, t: Self) -> (Self, Self) {
        let (mut sin, mut cos) = ([0.0; L], [0.0; L]);
        for l in 0..L {
            (sin[l], cos[l]) = f64::quadrant(s.0[l], c.0[l], t.0[l]);
        }
        (Lanes(sin), Lanes(cos))
    }

    #[inline(always)]
    fn all_reduced(x: Self) -> bool {
        let mut all = true;
        for l in 0..L {
            all &= f64::all_reduced(x.0[l]);
        }
        all
    }
}

impl<const L: usize> Vector for Lanes<L> {
    const L: usize = L;
    #[inline(always)]
    fn load(a: &[f64; MAX_LANES]) -> Self {
        let mut r = [0.0; L];
        r.copy_from_slice(&a[..L]);
        Lanes(r)
    }
    #[inline(always)]
    fn store(self, a: &mut [f64; MAX_LANES]) {
        a[..L].copy_from_slice(&self.0);
    }
}

/// A batch kernel over chunks of rows, generic over the [`Vector`] type.
pub(crate) trait VectorKernel {
    /// Processes the rows of `input` into `output`, `V::L` rows at a time.
    fn run<V: Vector>(&self, input: &[f64], output: &mut [f64]);
}

/// Runs `k` on one chunk with the widest vectors the CPU supports.
#[inline]
pub(crate) fn run_vectors<K: VectorKernel>(k: &K, input: &[f64], output: &mut [f64]) {
    run_vectors_with(Isa::detect(), k, input, output)
}

/// Runs `k` with the vectors of `isa`, or the baseline's when the CPU lacks `isa`.
#[inline]
pub(crate) fn run_vectors_with<K: VectorKernel>(
    isa: Isa,
    k: &K,
    input: &[f64],
    output: &mut [f64],
) {
    match isa {
        // SAFETY: the guard confirms the feature on this CPU, the one requirement
        // of calling a `#[target_feature]` function, and of the `F64x8`/`F64x4`
        // operations, whose values exist only inside these (see `x86`).
        #[cfg(target_arch = "x86_64")]
        Isa::Avx512 if std::is_x86_feature_detected!("avx512f") => unsafe {
            x86::run_avx512(k, input, output)
        },
        // SAFETY: as above, for AVX2.
        #[cfg(target_arch = "x86_64")]
        Isa::Avx2 if std::is_x86_feature_detected!("avx2") => unsafe {
            x86::run_avx2(k, input, output)
        },
        _ => k.run::<Lanes<2>>(input, output),
    }
}

/// The AVX-512 and AVX2 vectors.
///
/// SAFETY (the contract every `unsafe` block here relies on): a value of `F64x8`
/// or `F64x4` exists only inside `run_avx512` or `run_avx2`, which
/// [`run_vectors_with`] calls only after detecting AVX-512F or AVX2 on the running
/// CPU. The types are private to this module and only those two functions name
/// them, so every intrinsic below runs on a CPU that has it. The operations are
/// `#[inline(always)]`, so each inlines into the `#[target_feature]` function and
/// its intrinsic with it (checked in the disassembly: no calls in the lane loops).
/// Every operation is the IEEE operation of the `f64` code or the same bit
/// operation, lane by lane (no FMA), so the results are the scalar path's bits.
/// What it buys, against the `[f64; L]` lanes (fat LTO wheel, paper arm, one
/// thread, 2^14 rows in cache, best of 9 side by side in one process, load 4.6):
/// AVX-512 `position` 47.6 -> 101.8 M/s, `fk` 33.0 -> 46.4 M/s; on the AVX2 path
/// (callgrind) `position` 57.6M -> 28.2M instructions and `fk` 98.6M -> 43.7M for
/// 172k rows, stack moves 5.3M -> 0 and 28.8M -> 4.6M.
#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::*;
    use crate::math::Real;
    use crate::simd::trig::REDUCED_MAX;
    use std::arch::x86_64::*;
    use std::ops::{Add, Mul, Neg, Sub};

    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn run_avx512<K: VectorKernel>(k: &K, input: &[f64], output: &mut [f64]) {
        k.run::<F64x8>(input, output)
    }

    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn run_avx2<K: VectorKernel>(k: &K, input: &[f64], output: &mut [f64]) {
        k.run::<F64x4>(input, output)
    }

    /// Eight lanes in a `zmm` register.
    #[derive(Clone, Copy)]
    pub(super) struct F64x8(__m512d);

    /// Four lanes in a `ymm` register.
    #[derive(Clone, Copy)]
    pub(super) struct F64x4(__m256d);

    macro_rules! vector_ops {
        ($t:ident, $l:literal, $add:ident, $sub:ident, $mul:ident, $set1:ident,
         $loadu:ident, $storeu:ident, $neg:expr $(, $rows8:item)*) => {
            impl Add for $t {
                type Output = Self;
                #[inline(always)]
                fn add(self, o: Self) -> Self {
                    // SAFETY: see the module contract.
                    unsafe { $t($add(self.0, o.0)) }
                }
            }
            impl Sub for $t {
                type Output = Self;
                #[inline(always)]
                fn sub(self, o: Self) -> Self {
                    // SAFETY: see the module contract.
                    unsafe { $t($sub(self.0, o.0)) }
                }
            }
            impl Mul for $t {
                type Output = Self;
                #[inline(always)]
                fn mul(self, o: Self) -> Self {
                    // SAFETY: see the module contract.
                    unsafe { $t($mul(self.0, o.0)) }
                }
            }
            impl Neg for $t {
                type Output = Self;
                #[inline(always)]
                fn neg(self) -> Self {
                    // SAFETY: see the module contract.
                    unsafe { $t($neg(self.0)) }
                }
            }
            impl Real for $t {
                #[inline(always)]
                fn splat(v: f64) -> Self {
                    // SAFETY: see the module contract.
                    unsafe { $t($set1(v)) }
                }
            }
            impl Vector for $t {
                const L: usize = $l;
                $($rows8)*
                #[inline(always)]
                fn load(a: &[f64; MAX_LANES]) -> Self {
                    // SAFETY: `a` holds MAX_LANES >= L values; the module contract.
                    unsafe { $t($loadu(a.as_ptr())) }
                }
                #[inline(always)]
                fn store(self, a: &mut [f64; MAX_LANES]) {
                    // SAFETY: `a` holds MAX_LANES >= L values; the module contract.
                    unsafe { $storeu(a.as_mut_ptr(), self.0) }
                }
            }
        };
    }

    /// The 8×8 transpose of `v` (three stages of shuffles) stored row `l` at
    /// `out + stride · l`: 24 shuffles and 8 stores where lane-by-lane copies
    /// take 64 loads and 64 stores.
    ///
    /// # Safety
    /// AVX-512F, and `out[..stride · 7 + 8]` writable.
    #[inline(always)]
    unsafe fn transpose8_store(v: &[F64x8; 8], out: *mut f64, stride: usize) {
        for (l, row) in transpose8(v).into_iter().enumerate() {
            _mm512_storeu_pd(out.add(stride * l), row);
        }
    }

    /// Eight poses, row `l` values 0..8 in lane `l` of `lo` and 8..16 in `hi`,
    /// to the 1024 bytes at `out` with non-temporal stores: the 16 transposed
    /// vectors `w_k` (`out + 8k`) realigned to the cache lines by one
    /// `permutex2var` each, the 15 lines inside streamed, the parts of the
    /// first and last line (shared with the neighbouring group) stored normally.
    ///
    /// # Safety
    /// AVX-512F, `out[..128]` writable and 8-byte aligned.
    #[inline(always)]
    unsafe fn stream_poses8(lo: &[F64x8; 8], hi: &[F64x8; 8], out: *mut f64) {
        let (a, b) = (transpose8(lo), transpose8(hi));
        let w = |k: usize| {
            if k.is_multiple_of(2) {
                a[k / 2]
            } else {
                b[k / 2]
            }
        };
        // m: how many values `out` lies past a 64-byte boundary
        let m = (out as usize / 8) % 8;
        if m == 0 {
            for k in 0..16 {
                _mm512_stream_pd(out.add(8 * k), w(k));
            }
            return;
        }
        // line k (at out − m + 8k) holds the last m values of w_{k−1}, then the
        // first 8 − m of w_k: lane j is value j + 8 − m of (w_{k−1}, w_k)
        let idx = _mm512_add_epi64(
            _mm512_set_epi64(7, 6, 5, 4, 3, 2, 1, 0),
            _mm512_set1_epi64(8 - m as i64),
        );
        let head: __mmask8 = 0xFF >> m;
        _mm512_mask_storeu_pd(out, head, w(0));
        let line = out.sub(m);
        for k in 1..16 {
            let v = _mm512_permutex2var_pd(w(k - 1), idx, w(k));
            _mm512_stream_pd(line.add(8 * k), v);
        }
        // the last m values of w_15, lanes 0..m of its rotation by the same index
        let tail: __mmask8 = (1 << m) - 1;
        _mm512_mask_storeu_pd(out.add(128 - m), tail, _mm512_permutexvar_pd(idx, w(15)));
    }

    /// The rows of the 8×8 transpose of `v` (lane `l` of `v[k]` is lane `k` of
    /// row `l`).
    ///
    /// # Safety
    /// AVX-512F.
    #[inline(always)]
    unsafe fn transpose8(v: &[F64x8; 8]) -> [__m512d; 8] {
        let r = |k: usize| v[k].0;
        // t_{2i}, t_{2i+1}: the even and the odd lanes of r_{2i} and r_{2i+1}, interleaved
        let (t0, t1) = (
            _mm512_unpacklo_pd(r(0), r(1)),
            _mm512_unpackhi_pd(r(0), r(1)),
        );
        let (t2, t3) = (
            _mm512_unpacklo_pd(r(2), r(3)),
            _mm512_unpackhi_pd(r(2), r(3)),
        );
        let (t4, t5) = (
            _mm512_unpacklo_pd(r(4), r(5)),
            _mm512_unpackhi_pd(r(4), r(5)),
        );
        let (t6, t7) = (
            _mm512_unpacklo_pd(r(6), r(7)),
            _mm512_unpackhi_pd(r(6), r(7)),
        );
        // u_j: lanes j and j + 4 of four rows
        let lo = _mm512_set_epi64(13, 12, 5, 4, 9, 8, 1, 0);
        let hi = _mm512_set_epi64(15, 14, 7, 6, 11, 10, 3, 2);
        let (u0, u1) = (
            _mm512_permutex2var_pd(t0, lo, t2),
            _mm512_permutex2var_pd(t1, lo, t3),
        );
        let (u2, u3) = (
            _mm512_permutex2var_pd(t0, hi, t2),
            _mm512_permutex2var_pd(t1, hi, t3),
        );
        let (u4, u5) = (
            _mm512_permutex2var_pd(t4, lo, t6),
            _mm512_permutex2var_pd(t5, lo, t7),
        );
        let (u6, u7) = (
            _mm512_permutex2var_pd(t4, hi, t6),
            _mm512_permutex2var_pd(t5, hi, t7),
        );
        [
            _mm512_shuffle_f64x2::<0x44>(u0, u4),
            _mm512_shuffle_f64x2::<0x44>(u1, u5),
            _mm512_shuffle_f64x2::<0x44>(u2, u6),
            _mm512_shuffle_f64x2::<0x44>(u3, u7),
            _mm512_shuffle_f64x2::<0xEE>(u0, u4),
            _mm512_shuffle_f64x2::<0xEE>(u1, u5),
            _mm512_shuffle_f64x2::<0xEE>(u2, u6),
            _mm512_shuffle_f64x2::<0xEE>(u3, u7),
        ]
    }

    /// `-v`: the sign bit flipped, as `f64` negation does.
    #[inline(always)]
    unsafe fn neg512(v: __m512d) -> __m512d {
        _mm512_castsi512_pd(_mm512_xor_si512(
            _mm512_castpd_si512(v),
            _mm512_set1_epi64(i64::MIN),
        ))
    }

    /// `-v`: the sign bit flipped, as `f64` negation does.
    #[inline(always)]
    unsafe fn neg256(v: __m256d) -> __m256d {
        _mm256_xor_pd(v, _mm256_set1_pd(-0.0))
    }

    vector_ops!(
        F64x8,
        8,
        _mm512_add_pd,
        _mm512_sub_pd,
        _mm512_mul_pd,
        _mm512_set1_pd,
        _mm512_loadu_pd,
        _mm512_storeu_pd,
        neg512,
        #[inline(always)]
        fn store_rows8(v: &[Self; 8], out: &mut [f64], stride: usize) {
            assert!(out.len() >= stride * 7 + 8);
            // SAFETY: the module contract; the assertion bounds the eight stores.
            unsafe { transpose8_store(v, out.as_mut_ptr(), stride) }
        },
        #[inline(always)]
        fn store_poses(lo: &[Self; 8], hi: &[Self; 8], out: &mut [f64], stream: bool) {
            if !stream {
                Self::store_rows8(lo, out, 16);
                Self::store_rows8(hi, &mut out[8..], 16);
                return;
            }
            let out = &mut out[..128];
            // SAFETY: the module contract; `out` is 128 writable, aligned `f64`s.
            // What it buys: see `STREAM_MIN_BYTES`.
            unsafe { stream_poses8(lo, hi, out.as_mut_ptr()) }
        }
    );
    vector_ops!(
        F64x4,
        4,
        _mm256_add_pd,
        _mm256_sub_pd,
        _mm256_mul_pd,
        _mm256_set1_pd,
        _mm256_loadu_pd,
        _mm256_storeu_pd,
        neg256
    );

    // The bit operations of `<f64 as TrigReal>`, lane by lane.
    impl TrigReal for F64x8 {
        #[inline(always)]
        fn quadrant(s: Self, c: Self, t: Self) -> (Self, Self) {
            // SAFETY: see the module contract.
            unsafe {
                let q = _mm512_castpd_si512(t.0);
                let (one, two) = (_mm512_set1_epi64(1), _mm512_set1_epi64(2));
                let odd = _mm512_test_epi64_mask(q, one);
                let sin = _mm512_castpd_si512(_mm512_mask_blend_pd(odd, s.0, c.0));
                let cos = _mm512_castpd_si512(_mm512_mask_blend_pd(odd, c.0, s.0));
                let sin_sign = _mm512_slli_epi64::<62>(_mm512_and_si512(q, two));
                let cos_sign =
                    _mm512_slli_epi64::<62>(_mm512_and_si512(_mm512_add_epi64(q, one), two));
                (
                    F64x8(_mm512_castsi512_pd(_mm512_xor_si512(sin, sin_sign))),
                    F64x8(_mm512_castsi512_pd(_mm512_xor_si512(cos, cos_sign))),
                )
            }
        }

        #[inline(always)]
        fn all_reduced(x: Self) -> bool {
            // SAFETY: see the module contract.
            unsafe {
                let abs = _mm512_castsi512_pd(_mm512_and_si512(
                    _mm512_castpd_si512(x.0),
                    _mm512_set1_epi64(i64::MAX),
                ));
                _mm512_cmp_pd_mask::<_CMP_LE_OQ>(abs, _mm512_set1_pd(REDUCED_MAX)) == 0xFF
            }
        }
    }

    impl TrigReal for F64x4 {
        #[inline(always)]
        fn quadrant(s: Self, c: Self, t: Self) -> (Self, Self) {
            // SAFETY: see the module contract.
            unsafe {
                let q = _mm256_castpd_si256(t.0);
                let (one, two) = (_mm256_set1_epi64x(1), _mm256_set1_epi64x(2));
                let swap = _mm256_castsi256_pd(_mm256_sub_epi64(
                    _mm256_setzero_si256(),
                    _mm256_and_si256(q, one),
                ));
                let sin = _mm256_blendv_pd(s.0, c.0, swap);
                let cos = _mm256_blendv_pd(c.0, s.0, swap);
                let sin_sign = _mm256_slli_epi64::<62>(_mm256_and_si256(q, two));
                let cos_sign =
                    _mm256_slli_epi64::<62>(_mm256_and_si256(_mm256_add_epi64(q, one), two));
                (
                    F64x4(_mm256_xor_pd(sin, _mm256_castsi256_pd(sin_sign))),
                    F64x4(_mm256_xor_pd(cos, _mm256_castsi256_pd(cos_sign))),
                )
            }
        }

        #[inline(always)]
        fn all_reduced(x: Self) -> bool {
            // SAFETY: see the module contract.
            unsafe {
                let abs = _mm256_and_pd(x.0, _mm256_castsi256_pd(_mm256_set1_epi64x(i64::MAX)));
                let le = _mm256_cmp_pd::<_CMP_LE_OQ>(abs, _mm256_set1_pd(REDUCED_MAX));
                _mm256_movemask_pd(le) == 0xF
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simd::trig::{sincos, sincos_vector, REDUCED_MAX};

    /// `(sin x, cos x, −x)` of each value, `V::L` at a time (length a multiple of 8).
    struct SinCosNeg;

    #[allow(clippy::needless_range_loop)]
    impl VectorKernel for SinCosNeg {
        fn run<V: Vector>(&self, x: &[f64], out: &mut [f64]) {
            let mut g = [0.0; MAX_LANES];
            for r in (0..x.len()).step_by(V::L) {
                g[..V::L].copy_from_slice(&x[r..r + V::L]);
                let v = V::load(&g);
                let (s, c) = sincos_vector(v);
                let mut o = [[0.0; MAX_LANES]; 3];
                s.store(&mut o[0]);
                c.store(&mut o[1]);
                (-v).store(&mut o[2]);
                for l in 0..V::L {
                    for k in 0..3 {
                        out[3 * (r + l) + k] = o[k][l];
                    }
                }
            }
        }
    }

    /// Every width's vectors give the scalar path's bits: the polynomial range,
    /// its ends, the libm lanes beside polynomial lanes, non-finite values, ±0.
    #[test]
    fn every_width_equals_the_scalar_path_bit_for_bit() {
        let mut xs: Vec<f64> = (0..4000).map(|k| (k as f64 - 2000.0) * 0.0123).collect();
        xs.extend([
            0.0,
            -0.0,
            REDUCED_MAX,
            -REDUCED_MAX,
            REDUCED_MAX.next_up(),
            1e300,
        ]);
        xs.extend([
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            -3e9,
            5e-324,
            1.5,
        ]);
        xs.extend((0..36).map(|k| (k as f64 + 0.5) * std::f64::consts::FRAC_PI_4 * 1e4));
        xs.truncate(xs.len() / 8 * 8);
        for isa in Isa::available() {
            let mut out = vec![0.0; 3 * xs.len()];
            run_vectors_with(isa, &SinCosNeg, &xs, &mut out);
            for (i, &x) in xs.iter().enumerate() {
                let (s, c) = sincos(x);
                let want = [s.to_bits(), c.to_bits(), (-x).to_bits()];
                let got = [
                    out[3 * i].to_bits(),
                    out[3 * i + 1].to_bits(),
                    out[3 * i + 2].to_bits(),
                ];
                assert_eq!(got, want, "{isa:?} x = {x:e}");
            }
        }
    }
}
