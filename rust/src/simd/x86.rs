//! The AVX-512 and AVX2 vectors.
//!
//! SAFETY (the contract every `unsafe` block here relies on): a value of `F64x8`
//! or `F64x4` exists only inside `run_avx512` or `run_avx2`, which
//! [`run_vectors_with`] calls only after detecting AVX-512F or AVX2 on the running
//! CPU. The types are private to this module and only those two functions name
//! them, so every intrinsic below runs on a CPU that has it. The operations are
//! `#[inline(always)]`, so each inlines into the `#[target_feature]` function and
//! its intrinsic with it (checked in the disassembly: no calls in the lane loops).
//! Every operation is the IEEE operation of the `f64` code or the same bit
//! operation, lane by lane (no FMA), so the results are the scalar path's bits.

use super::*;
use crate::math::Real;
use crate::simd::trig::REDUCED_MAX;
use std::arch::x86_64::*;
use std::ops::{Add, Mul, Neg, Sub};

/// SFENCE: orders the non-temporal stores before the stores that follow.
#[inline]
pub(super) fn sfence() {
    // SAFETY: SFENCE is part of SSE, in every x86-64 CPU; it only orders stores.
    unsafe { _mm_sfence() }
}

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
    for k in 1..16 {
        let v = _mm512_permutex2var_pd(w(k - 1), idx, w(k));
        // line k starts at out + 8k − m, inside `out[..128]` (8k − m ≥ 1)
        _mm512_stream_pd(out.add(8 * k).sub(m), v);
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
            let cos_sign = _mm512_slli_epi64::<62>(_mm512_and_si512(_mm512_add_epi64(q, one), two));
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
            let cos_sign = _mm256_slli_epi64::<62>(_mm256_and_si256(_mm256_add_epi64(q, one), two));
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
