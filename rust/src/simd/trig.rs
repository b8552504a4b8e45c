//! Sine and cosine of one angle, computed together, one angle or several lanes at
//! once with the same arithmetic.
//!
//! For `|x| <= REDUCED_MAX` (2^20 rad): Cody–Waite reduction by π/2 with the
//! four-part constant of fdlibm's `e_rem_pio2.c` (`pio2_1`, `pio2_2`, `pio2_3`,
//! `pio2_3t`; the first three have at most 32 significant bits, so `n · pio2_k` is
//! exact for `|n| < 2^21`), then the minimax polynomials of Cephes `sin.c`
//! (S. L. Moshier, *Methods and Programs for Mathematical Functions*, 1989; `sincof`
//! and `coscof`, valid on `[−π/4, π/4]`) and the quadrant's swap and signs. Every
//! step is an IEEE add, multiply or bit operation (no FMA, no branch), so a lane of
//! [`sincos_lanes`] gives exactly what [`sincos`] gives for the same angle,
//! whatever vector width the compiler picks. Larger or non-finite arguments take
//! the platform libm (`f64::sin_cos`). `sin(−0)` is `+0`.
//!
//! Accuracy, tested against libm over `[−2^20, 2^20]` (random, near multiples of
//! π/2, and near ±π/4 boundaries): at most [`ULP_BOUND`] ulp of the libm result.

use crate::math::Real;

/// Arguments up to this magnitude take the polynomial path.
pub(crate) const REDUCED_MAX: f64 = 1_048_576.0;

/// The error bound of the polynomial path against libm, in units in the last place
/// of the libm result (asserted by the tests).
#[cfg(test)]
pub(crate) const ULP_BOUND: u64 = 2;

// fdlibm e_rem_pio2.c: π/2 = PIO2_1 + PIO2_2 + PIO2_3 + PIO2_3T (to 2^-159),
// written as fdlibm's decimal strings.
#[allow(clippy::excessive_precision)]
const PIO2_1: f64 = 1.570_796_326_734_125_614_17e0;
#[allow(clippy::excessive_precision)]
const PIO2_2: f64 = 6.077_100_506_303_965_976_60e-11;
#[allow(clippy::excessive_precision)]
const PIO2_3: f64 = 2.022_266_248_711_166_455_80e-21;
#[allow(clippy::excessive_precision)]
const PIO2_3T: f64 = 8.478_427_660_368_899_569_97e-32;

// Cephes sin.c: sin r = r + r z P(z), cos r = 1 − z/2 + z² Q(z), z = r².
#[allow(clippy::excessive_precision)]
const SIN: [f64; 6] = [
    1.589_623_015_765_465_680_60e-10,
    -2.505_074_776_285_780_728_66e-8,
    2.755_731_362_138_572_452_13e-6,
    -1.984_126_982_958_953_859_96e-4,
    8.333_333_333_322_118_588_78e-3,
    -1.666_666_666_666_663_072_95e-1,
];
#[allow(clippy::excessive_precision)]
const COS: [f64; 6] = [
    -1.135_853_652_138_768_173_00e-11,
    2.087_570_084_197_473_167_78e-9,
    -2.755_731_417_929_673_881_12e-7,
    2.480_158_728_885_170_453_48e-5,
    -1.388_888_888_887_305_641_16e-3,
    4.166_666_666_666_659_292_18e-2,
];

/// 1.5 · 2^52: adding it rounds a value below 2^51 in magnitude to the nearest
/// integer (ties to even), which then sits in the low mantissa bits.
const ROUNDER: f64 = 6_755_399_441_055_744.0;

/// The numbers the polynomial path is written for: `f64`, and the lane vectors of
/// `simd` (each lane gets the `f64` operations, so the same bits).
pub(crate) trait TrigReal: Real {
    /// The quadrant's swap and signs: `(sin, cos)` of the angle from the
    /// polynomials' `s` and `c` and from `t` (`x · 2/π + ROUNDER`, whose low
    /// mantissa bits hold the quadrant).
    fn quadrant(s: Self, c: Self, t: Self) -> (Self, Self);
    /// Whether every lane takes the polynomial path (false for NaN and ±inf).
    fn all_reduced(x: Self) -> bool;
}

impl TrigReal for f64 {
    #[inline(always)]
    fn quadrant(s: f64, c: f64, t: f64) -> (f64, f64) {
        let quadrant = t.to_bits();
        // quadrant k: (sin, cos) = (s, c), (c, −s), (−s, −c), (−c, s)
        let swap = 0u64.wrapping_sub(quadrant & 1);
        let (sb, cb) = (s.to_bits(), c.to_bits());
        let sin = (cb & swap) | (sb & !swap);
        let cos = (sb & swap) | (cb & !swap);
        let sin_sign = (quadrant & 2) << 62;
        let cos_sign = (quadrant.wrapping_add(1) & 2) << 62;
        (
            f64::from_bits(sin ^ sin_sign),
            f64::from_bits(cos ^ cos_sign),
        )
    }

    #[inline(always)]
    fn all_reduced(x: f64) -> bool {
        in_reduced_range(x)
    }
}

#[allow(clippy::needless_range_loop)] // index loop: see `sincos_lanes`
#[inline(always)]
fn horner<R: Real>(c: &[f64; 6], z: R) -> R {
    let mut p = R::splat(c[0]);
    for k in 1..6 {
        p = p * z + R::splat(c[k]);
    }
    p
}

/// The polynomial path for one angle or a vector of them (any input; meaningful
/// for `|x| <= REDUCED_MAX`).
#[inline(always)]
pub(crate) fn sincos_reduced<R: TrigReal>(x: R) -> (R, R) {
    let t = x * R::splat(std::f64::consts::FRAC_2_PI) + R::splat(ROUNDER);
    let n = t - R::splat(ROUNDER);
    let r = x
        - n * R::splat(PIO2_1)
        - n * R::splat(PIO2_2)
        - n * R::splat(PIO2_3)
        - n * R::splat(PIO2_3T);
    let z = r * r;
    let s = r + r * z * horner(&SIN, z);
    let c = R::splat(1.0) - R::splat(0.5) * z + z * z * horner(&COS, z);
    R::quadrant(s, c, t)
}

/// Whether `x` takes the polynomial path (false for NaN and ±inf).
#[inline(always)]
pub(crate) fn in_reduced_range(x: f64) -> bool {
    x.abs() <= REDUCED_MAX
}

/// `(sin x, cos x)` of every lane.
// Index loops and no closures, here and in all code the lane kernels inline:
// an iterator adapter (`zip`, `fold`, `all`, array `map`) the optimiser leaves as
// a call is compiled without the kernel's `#[target_feature]`, and the lane code
// inside it falls back to the baseline, through the stack.
#[allow(clippy::needless_range_loop)]
#[inline(always)]
pub(crate) fn sincos_lanes<const L: usize>(x: &[f64; L]) -> ([f64; L], [f64; L]) {
    let mut s = [0.0; L];
    let mut c = [0.0; L];
    for l in 0..L {
        (s[l], c[l]) = sincos_reduced(x[l]);
    }
    let mut all = true;
    for l in 0..L {
        all &= in_reduced_range(x[l]);
    }
    if !all {
        for l in 0..L {
            if !in_reduced_range(x[l]) {
                (s[l], c[l]) = x[l].sin_cos();
            }
        }
    }
    (s, c)
}

/// `(sin x, cos x)`: one lane of [`sincos_lanes`].
#[inline(always)]
pub(crate) fn sincos(x: f64) -> (f64, f64) {
    let (s, c) = sincos_lanes(&[x]);
    (s[0], c[0])
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Distance in ulp of `a` from `b` (same sign assumed close; 0 for equal values).
    fn ulps(a: f64, b: f64) -> u64 {
        if a == b {
            return 0;
        }
        let key = |v: f64| {
            let i = v.to_bits() as i64;
            if i < 0 {
                i64::MIN - i
            } else {
                i
            }
        };
        key(a).abs_diff(key(b))
    }

    fn check(x: f64) -> u64 {
        let (s, c) = sincos(x);
        let (ls, lc) = x.sin_cos();
        ulps(s, ls).max(ulps(c, lc))
    }

    #[test]
    fn within_the_ulp_bound_on_a_dense_sweep() {
        // 2 · 10^6 points, denser near 0 (where robot joints live) and out to 2^20
        let mut worst = (0, 0.0);
        for k in 0..1_000_000 {
            let u = (k as f64 + 0.5) / 1e6;
            for x in [u * 8.0 - 4.0, (u * 2.0 - 1.0) * REDUCED_MAX] {
                let e = check(x);
                if e > worst.0 {
                    worst = (e, x);
                }
            }
        }
        assert!(worst.0 <= ULP_BOUND, "{} ulp at x = {:e}", worst.0, worst.1);
    }

    #[test]
    fn near_multiples_of_a_quarter_turn_and_the_octant_ends() {
        let quarter = std::f64::consts::FRAC_PI_2;
        for k in -2000i64..=2000 {
            for base in [k as f64 * quarter, (k as f64 + 0.5) * quarter] {
                let mut x = base;
                for _ in 0..4 {
                    assert!(check(x) <= ULP_BOUND, "x = {x:e}");
                    x = x.next_up();
                }
                let mut x = base;
                for _ in 0..4 {
                    assert!(check(x) <= ULP_BOUND, "x = {x:e}");
                    x = x.next_down();
                }
            }
        }
    }

    #[test]
    fn exact_values_and_the_libm_path() {
        assert_eq!(sincos(0.0), (0.0, 1.0));
        for x in [REDUCED_MAX.next_up(), -3e9, 1e300, f64::MAX] {
            assert_eq!(sincos(x), x.sin_cos(), "x = {x:e}");
        }
        for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let (s, c) = sincos(x);
            assert!(s.is_nan() && c.is_nan());
        }
    }

    #[test]
    fn the_reduction_constants_multiply_exactly() {
        // n · PIO2_k is exact when n has at most 53 − bits(PIO2_k) bits
        let bits = |v: f64| 53 - (v.to_bits() & ((1 << 52) - 1) | (1 << 52)).trailing_zeros();
        let n_max = REDUCED_MAX * std::f64::consts::FRAC_2_PI + 1.0;
        for p in [PIO2_1, PIO2_2, PIO2_3] {
            assert!(n_max.log2().ceil() as u32 + bits(p) <= 53);
        }
    }

    proptest! {
        #[test]
        fn lanes_equal_single_calls_and_libm(xs in prop::array::uniform8(
            prop_oneof![-10.0f64..10.0, -2e6f64..2e6, prop::num::f64::ANY]
        )) {
            let (s, c) = sincos_lanes(&xs);
            for l in 0..8 {
                let (s1, c1) = sincos(xs[l]);
                prop_assert_eq!(s[l].to_bits(), s1.to_bits());
                prop_assert_eq!(c[l].to_bits(), c1.to_bits());
                if xs[l].is_finite() {
                    prop_assert!(check(xs[l]) <= ULP_BOUND, "x = {:e}", xs[l]);
                }
            }
        }
    }
}
