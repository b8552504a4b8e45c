//! Unit directions bucketed by a uniform grid of cubes over `[-1, 1]³`: the exact
//! nearest-direction and radius searches behind [`super::Directions`]' cube-map
//! table and neighbour graph, in time proportional to the directions near the
//! query instead of all of them.
//!
//! For unit vectors the chord and the dot product are tied,
//! `|a − b|² = 2 − 2 a·b`, so "every direction within chord `r`" is "every
//! direction with `a·b ≥ 1 − r²/2`". The cubes a query visits cover the ball of
//! radius `r` around it (their indices are monotone in each coordinate), so the
//! directions visited are a superset of those within `r`; callers keep the ones
//! they want by the same dot product they would compute over the whole set.

/// Margin on the dot product when deciding that a search radius was large enough:
/// far above the rounding of a dot product of unit vectors (~1e-16), far below
/// any spacing of a set of at most [`super::MAX_DIRECTIONS`].
const DOT_MARGIN: f64 = 1e-12;
/// Most cubes along an axis (at most 2·10⁶ cubes in all).
const MAX_CUBES: usize = 128;

#[inline(always)]
fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// The directions of a set, grouped by cube.
#[derive(Debug, Clone)]
pub(super) struct Buckets {
    /// Cubes per axis.
    m: usize,
    /// Cube edge, `2 / m`.
    h: f64,
    /// Directions of cube `c`: `members[start[c]..start[c + 1]]`, ascending.
    start: Vec<u32>,
    members: Vec<u32>,
}

impl Buckets {
    /// Buckets of `dirs` (unit vectors), with cubes about as wide as the spacing
    /// `√(4π / len)` of a uniform set of `dirs.len()` directions.
    pub(super) fn new(dirs: &[[f64; 3]]) -> Buckets {
        let spacing = (4.0 * std::f64::consts::PI / dirs.len().max(1) as f64).sqrt();
        let m = ((2.0 / spacing).ceil() as usize).clamp(1, MAX_CUBES);
        let mut b = Buckets {
            m,
            h: 2.0 / m as f64,
            start: vec![0; m * m * m + 1],
            members: vec![0; dirs.len()],
        };
        // A counting sort by cube, directions ascending within each cube.
        let cubes: Vec<usize> = dirs.iter().map(|d| b.cube_of(d)).collect();
        for &c in &cubes {
            b.start[c + 1] += 1;
        }
        for c in 0..m * m * m {
            b.start[c + 1] += b.start[c];
        }
        let mut next = b.start.clone();
        for (k, &c) in cubes.iter().enumerate() {
            b.members[next[c] as usize] = k as u32;
            next[c] += 1;
        }
        b
    }

    /// The cube index of coordinate `x` (clamped into the grid).
    #[inline(always)]
    fn axis(&self, x: f64) -> usize {
        // Float-to-int casts saturate: below the grid gives 0.
        (((x + 1.0) / self.h) as usize).min(self.m - 1)
    }

    fn cube_of(&self, d: &[f64; 3]) -> usize {
        (self.axis(d[0]) * self.m + self.axis(d[1])) * self.m + self.axis(d[2])
    }

    /// Calls `f(k)` for every direction `k` of the cubes that meet the ball of
    /// radius `r` around `c`: every direction within chord `r` of `c`, and some
    /// farther ones.
    pub(super) fn visit(&self, c: &[f64; 3], r: f64, mut f: impl FnMut(u32)) {
        let lo: [usize; 3] = std::array::from_fn(|a| self.axis(c[a] - r));
        let hi: [usize; 3] = std::array::from_fn(|a| self.axis(c[a] + r));
        for i in lo[0]..=hi[0] {
            for j in lo[1]..=hi[1] {
                let row = (i * self.m + j) * self.m;
                let (a, b) = (self.start[row + lo[2]], self.start[row + hi[2] + 1]);
                for &k in &self.members[a as usize..b as usize] {
                    f(k);
                }
            }
        }
    }

    /// The largest dot product of `c` (a unit vector) with a direction of `dirs`
    /// (the set bucketed), `-1` for an empty set: the same value as a fold over
    /// every direction.
    pub(super) fn best_dot(&self, dirs: &[[f64; 3]], c: &[f64; 3]) -> f64 {
        let mut r = 2.0 * self.h;
        loop {
            let mut best = -1.0f64;
            self.visit(c, r, |k| best = best.max(dot(c, &dirs[k as usize])));
            // Every direction not visited is farther than chord `r`: its dot
            // product is below `1 − r²/2`.
            if r >= 2.0 || best >= 1.0 - 0.5 * r * r + DOT_MARGIN {
                return best;
            }
            r *= 2.0;
        }
    }

    /// The directions `k` of `dirs` with `dot(c, dirs[k]) >= min_dot`, ascending,
    /// where every such direction lies within chord `r` of `c`.
    pub(super) fn at_least(
        &self,
        dirs: &[[f64; 3]],
        c: &[f64; 3],
        r: f64,
        min_dot: f64,
    ) -> Vec<u32> {
        let mut out = Vec::new();
        self.visit(c, r, |k| {
            if dot(c, &dirs[k as usize]) >= min_dot {
                out.push(k);
            }
        });
        out.sort_unstable();
        out
    }

    /// Directions other than `j` that include its `count` nearest ones (largest
    /// dot products with `dirs[j]`, ties included), unordered.
    pub(super) fn near(&self, dirs: &[[f64; 3]], j: usize, count: usize) -> Vec<u32> {
        let c = &dirs[j];
        let mut r = 2.0 * self.h;
        loop {
            let mut found: Vec<(f64, u32)> = Vec::new();
            self.visit(c, r, |k| {
                if k as usize != j {
                    found.push((dot(c, &dirs[k as usize]), k));
                }
            });
            let enough = found.len() >= count && {
                // The `count`-th largest dot product found.
                let kth = found.len() - count;
                found.select_nth_unstable_by(kth, |a, b| a.0.total_cmp(&b.0));
                found[kth].0 >= 1.0 - 0.5 * r * r + DOT_MARGIN
            };
            if r >= 2.0 || enough {
                return found.into_iter().map(|(_, k)| k).collect();
            }
            r *= 2.0;
        }
    }
}
