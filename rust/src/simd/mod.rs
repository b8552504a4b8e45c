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
//! ([`run_vectors`] dispatches the same way): see [`Vector`] for why.

pub(crate) mod trig;

use crate::math::Lanes;
use trig::{in_reduced_range, sincos_reduced, TrigReal};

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
        // of calling a `#[target_feature]` function. Every function the lane code
        // calls must inline into it (no iterator adapters or closures: see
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
/// the `[f64; L]` lanes' scalar operations and split them into 2- and 4-wide
/// pieces, with stack moves between them (seen in the disassembly of the batch
/// kernels).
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
    #[cfg(target_arch = "x86_64")]
    x86::sfence()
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

/// `(sin x, cos x)` of every lane of a vector: [`sincos_reduced`] on the whole
/// vector, and libm for the lanes beyond its range.
#[allow(clippy::needless_range_loop)]
#[inline(always)]
pub(crate) fn sincos_vector<V: Vector>(x: V) -> (V, V) {
    let (s, c) = sincos_reduced(x);
    if V::all_reduced(x) {
        return (s, c);
    }
    let (mut xs, mut ss, mut cs) = ([0.0; MAX_LANES], [0.0; MAX_LANES], [0.0; MAX_LANES]);
    x.store(&mut xs);
    s.store(&mut ss);
    c.store(&mut cs);
    for l in 0..V::L {
        if !in_reduced_range(xs[l]) {
            (ss[l], cs[l]) = xs[l].sin_cos();
        }
    }
    (V::load(&ss), V::load(&cs))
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

/// The AVX-512 and AVX2 vectors: every intrinsic of the crate, in one file to audit.
#[cfg(target_arch = "x86_64")]
mod x86;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simd::sincos_vector;
    use crate::simd::trig::{sincos, REDUCED_MAX};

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
