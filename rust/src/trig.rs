//! Sine and cosine of one angle, computed together.

/// `(sin x, cos x)`.
#[inline(always)]
pub(crate) fn sincos(x: f64) -> (f64, f64) {
    x.sin_cos()
}
