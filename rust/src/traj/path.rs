//! The geometric path of a time-optimal trajectory: one shared parameter `s` and a
//! cubic Hermite interpolant per joint, its knot slopes by [`Shape`] (PCHIP or the
//! limit-respecting natural spline; see the `traj` module documentation).

use super::*;
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Shape {
    /// C² natural cubic spline, PCHIP slopes on the segments that would leave the limits.
    #[default]
    Spline,
    /// Monotone PCHIP on every segment (inside the box of every two knots).
    Pchip,
}

/// A shared-parameter cubic Hermite path through knots (see the module documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct KnotPath {
    /// Number of joints.
    pub n: usize,
    /// `(N,)` path parameter of every knot, `s[0] = 0`, strictly increasing.
    pub s: Vec<f64>,
    /// `(N, n)` knots, row-major.
    pub q: Vec<f64>,
    /// `(N, n)` slopes `dq/ds` at the knots, row-major.
    pub d: Vec<f64>,
}

/// Fritsch–Butland slopes of one joint (SciPy's `PchipInterpolator._find_derivatives`).
pub(super) fn pchip_slopes(h: &[f64], m: &[f64]) -> Vec<f64> {
    let segs = m.len();
    if segs == 1 {
        return vec![m[0], m[0]];
    }
    let mut d = vec![0.0; segs + 1];
    for k in 1..segs {
        let (m0, m1) = (m[k - 1], m[k]);
        if m0 == 0.0 || m1 == 0.0 || (m0 > 0.0) != (m1 > 0.0) {
            continue;
        }
        let w1 = 2.0 * h[k] + h[k - 1];
        let w2 = h[k] + 2.0 * h[k - 1];
        d[k] = (w1 + w2) / (w1 / m0 + w2 / m1);
    }
    let edge = |h0: f64, h1: f64, m0: f64, m1: f64| {
        let e = ((2.0 * h0 + h1) * m0 - h0 * m1) / (h0 + h1);
        if e.signum() != m0.signum() || e == 0.0 || m0 == 0.0 {
            0.0
        } else if m0.signum() != m1.signum() && e.abs() > 3.0 * m0.abs() {
            3.0 * m0
        } else {
            e
        }
    };
    d[0] = edge(h[0], h[1], m[0], m[1]);
    d[segs] = edge(h[segs - 1], h[segs - 2], m[segs - 1], m[segs - 2]);
    d
}

/// Slopes of the natural (zero second derivative at both ends) C² cubic spline with
/// steps `h` and secants `m`: the tridiagonal system
/// `h_k d_{k-1} + 2 (h_{k-1} + h_k) d_k + h_{k-1} d_{k+1} = 3 (h_k m_{k-1} + h_{k-1} m_k)`,
/// `2 d_0 + d_1 = 3 m_0`, `d_{N-2} + 2 d_{N-1} = 3 m_{N-2}`, by the Thomas algorithm
/// (diagonally dominant, no pivoting needed).
pub(super) fn spline_slopes(h: &[f64], m: &[f64]) -> Vec<f64> {
    let nk = m.len() + 1;
    let (mut sub, mut diag, mut sup, mut rhs) =
        (vec![0.0; nk], vec![0.0; nk], vec![0.0; nk], vec![0.0; nk]);
    diag[0] = 2.0;
    sup[0] = 1.0;
    rhs[0] = 3.0 * m[0];
    for k in 1..nk - 1 {
        sub[k] = h[k];
        diag[k] = 2.0 * (h[k - 1] + h[k]);
        sup[k] = h[k - 1];
        rhs[k] = 3.0 * (h[k] * m[k - 1] + h[k - 1] * m[k]);
    }
    sub[nk - 1] = 1.0;
    diag[nk - 1] = 2.0;
    rhs[nk - 1] = 3.0 * m[nk - 2];
    for k in 1..nk {
        let w = sub[k] / diag[k - 1];
        diag[k] -= w * sup[k - 1];
        rhs[k] -= w * rhs[k - 1];
    }
    let mut d = vec![0.0; nk];
    d[nk - 1] = rhs[nk - 1] / diag[nk - 1];
    for k in (0..nk - 1).rev() {
        d[k] = (rhs[k] - sup[k] * d[k + 1]) / diag[k];
    }
    d
}

impl KnotPath {
    /// The path through `q` (`(N, n)` row-major, N >= 2, finite) with chord-length
    /// parameter in joint space scaled by `scale` (positive, finite; e.g. `vmax`),
    /// inside `[lower, upper]` per joint (`Shape::Spline`; `None`: unbounded).
    ///
    /// # Errors
    /// [`Error::OutOfRange`] for fewer than two knots or two equal consecutive knots;
    /// [`Error::LimitLength`] if `scale` has not `n` values.
    pub fn new(
        q: &[f64],
        n: usize,
        scale: &[f64],
        shape: Shape,
        lower: Option<&[f64]>,
        upper: Option<&[f64]>,
    ) -> Result<Self> {
        if n == 0 || !q.len().is_multiple_of(n) || q.len() / n < 2 {
            return Err(Error::OutOfRange {
                name: "q_knots",
                message: format!(
                    "expected shape (N, n) with N >= 2 knots and n >= 1 joints, got {} values for n = {n}",
                    q.len()
                ),
            });
        }
        if scale.len() != n {
            return Err(Error::LimitLength {
                name: "vmax",
                expected: n,
                got: scale.len(),
            });
        }
        let nk = q.len() / n;
        let mut s = vec![0.0; nk];
        for k in 1..nk {
            let ds = (0..n)
                .map(|j| ((q[k * n + j] - q[(k - 1) * n + j]) / scale[j]).powi(2))
                .sum::<f64>()
                .sqrt();
            if ds.is_nan() || ds <= 0.0 {
                return Err(Error::OutOfRange {
                    name: "q_knots",
                    message: format!(
                        "knots {} and {k} are equal: a path through knots needs distinct consecutive knots (drop the repeat)",
                        k - 1
                    ),
                });
            }
            s[k] = s[k - 1] + ds;
        }
        let h: Vec<f64> = s.windows(2).map(|w| w[1] - w[0]).collect();
        let mut d = vec![0.0; nk * n];
        for j in 0..n {
            let m: Vec<f64> = (0..nk - 1)
                .map(|k| (q[(k + 1) * n + j] - q[k * n + j]) / h[k])
                .collect();
            for (k, v) in pchip_slopes(&h, &m).into_iter().enumerate() {
                d[k * n + j] = v;
            }
        }
        let mut path = KnotPath {
            n,
            s,
            q: q.to_vec(),
            d,
        };
        if shape == Shape::Spline {
            let bound = |b: Option<&[f64]>, j: usize, inf: f64| b.map_or(inf, |v| v[j]);
            for j in 0..n {
                let lo = bound(lower, j, f64::NEG_INFINITY);
                let hi = bound(upper, j, f64::INFINITY);
                path.spline_within(j, &h, lo, hi);
            }
        }
        Ok(path)
    }

    /// Replaces joint `j`'s PCHIP slopes by the natural spline's, then restores the
    /// PCHIP slopes at both knots of every segment that leaves `[lo, hi]`.
    fn spline_within(&mut self, j: usize, h: &[f64], lo: f64, hi: f64) {
        let (n, nk) = (self.n, self.knots());
        let pchip: Vec<f64> = (0..nk).map(|k| self.d[k * n + j]).collect();
        let m: Vec<f64> = (0..nk - 1)
            .map(|k| (self.q[(k + 1) * n + j] - self.q[k * n + j]) / h[k])
            .collect();
        for (k, v) in spline_slopes(h, &m).into_iter().enumerate() {
            self.d[k * n + j] = v;
        }
        // Rounds: every segment that leaves under the slopes at the start of a round
        // gets the PCHIP slopes on both knots, until a round changes nothing. Only
        // a segment with a knot changed in the last round can start to leave (the
        // others keep their cubic), so a round looks at those alone: linear in the
        // number of knots overall, and the same slopes as looking at every segment.
        let mut candidates: Vec<usize> = (0..nk - 1).collect();
        loop {
            let leaving: Vec<usize> = candidates
                .iter()
                .copied()
                .filter(|&k| {
                    let (a, b) = self.range(k, j);
                    a < lo || b > hi
                })
                .collect();
            let mut changed = Vec::new();
            for k in leaving {
                for kk in [k, k + 1] {
                    if self.d[kk * n + j] != pchip[kk] {
                        changed.push(kk);
                    }
                    self.d[kk * n + j] = pchip[kk];
                }
            }
            if changed.is_empty() {
                break;
            }
            // the segments on either side of each changed knot
            candidates = changed
                .iter()
                .flat_map(|&kk| [kk.checked_sub(1), (kk + 1 < nk).then_some(kk)])
                .flatten()
                .collect();
            candidates.sort_unstable();
            candidates.dedup();
        }
    }

    /// Exact `(min, max)` of joint `j` on segment `k`.
    fn range(&self, k: usize, j: usize) -> (f64, f64) {
        let h = self.s[k + 1] - self.s[k];
        let [c0, c1, c2, c3] = self.taylor(k, j, 0.0);
        let mut lo = c0.min(self.taylor(k, j, h)[0]);
        let mut hi = c0.max(self.taylor(k, j, h)[0]);
        for w in quadratic_roots(3.0 * c3, 2.0 * c2, c1)
            .into_iter()
            .flatten()
        {
            if w > 0.0 && w < h {
                let v = self.taylor(k, j, w)[0];
                lo = lo.min(v);
                hi = hi.max(v);
            }
        }
        (lo, hi)
    }

    /// Number of knots.
    pub fn knots(&self) -> usize {
        self.s.len()
    }

    /// Taylor coefficients `[q, q', q''/2, q'''/6]` of joint `j` at offset `w` into
    /// segment `k` (`0 <= w <= s[k+1] - s[k]`), from segment `k`'s cubic.
    pub fn taylor(&self, k: usize, j: usize, w: f64) -> [f64; 4] {
        let n = self.n;
        let h = self.s[k + 1] - self.s[k];
        let (q0, q1) = (self.q[k * n + j], self.q[(k + 1) * n + j]);
        let (d0, d1) = (self.d[k * n + j], self.d[(k + 1) * n + j]);
        let m = (q1 - q0) / h;
        let c2 = (3.0 * m - 2.0 * d0 - d1) / h;
        let c3 = (d0 + d1 - 2.0 * m) / (h * h);
        [
            q0 + w * (d0 + w * (c2 + w * c3)),
            d0 + w * (2.0 * c2 + 3.0 * c3 * w),
            c2 + 3.0 * c3 * w,
            c3,
        ]
    }
}
