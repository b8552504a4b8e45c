//! Deterministic random and quasi-random numbers: Halton radical inverses.

/// Primes of the Halton sequence's coordinates, one per joint.
pub(crate) const PRIMES: [u64; 24] = [
    2, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37, 41, 43, 47, 53, 59, 61, 67, 71, 73, 79, 83, 89,
];

/// The radical inverse of `k` in base `b` (van der Corput), in `[0, 1)`.
pub(crate) fn radical_inverse(mut k: u64, b: u64) -> f64 {
    let inv = 1.0 / b as f64;
    let (mut f, mut x) = (inv, 0.0);
    while k > 0 {
        x += f * (k % b) as f64;
        k /= b;
        f *= inv;
    }
    x
}
