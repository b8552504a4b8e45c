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
        // configurations on one thread of the shared 2-core machine: position 10.7–
        // 12.8 M/s with AVX-512 and 8.5–8.9 with AVX2 against 4.4–4.8 baseline, fk
        // 7.9–12.6 and 4.6–4.8 against 2.0–3.6. Every function the lane code calls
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
