//! The one integer voxel lattice: a box of voxels on the multiples of the voxel size, its indices, and cropping to the occupied voxels.

use crate::error::{Error, Result};
use crate::simd::LaneKernel;
use crate::workspace::reach::check_voxel;

/// A regular box of voxels on the lattice of multiples of `voxel`: voxel
/// `(i, j, k)` holds the points `p` with `floor(p · (1/voxel)) = base + (i, j, k)`
/// (componentwise), i.e. it spans `origin + [i, i+1)·voxel`, `origin = base·voxel`.
///
/// The lattice index `floor(p · (1/voxel))` does not depend on the box, so a point
/// lands in the same voxel whatever the box and its cropping; Python's
/// `ReachabilityMap.voxel_index` computes the same expression bit for bit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VoxelBox {
    pub origin: [f64; 3],
    pub voxel: f64,
    pub dims: [usize; 3],
    /// Lattice index of voxel (0, 0, 0).
    pub base: [i64; 3],
}

/// `floor(x)` for `|x| < 2^62`, without a libm call on baseline x86-64.
#[inline(always)]
pub(crate) fn floor_i64(x: f64) -> i64 {
    let t = x as i64;
    t - ((x < t as f64) as i64)
}

impl VoxelBox {
    /// The smallest box of lattice voxels that contains `[lo, hi]`.
    ///
    /// # Errors
    /// `voxel` not a finite number > 0, non-finite bounds, more than 2⁴⁰ voxels.
    ///
    /// # Examples
    /// ```
    /// use arm5dof::workspace::voxel::VoxelBox;
    /// let b = VoxelBox::covering([-0.5, 0.0, 1.2], [1.0, 0.1, 1.3], 0.5).unwrap();
    /// assert_eq!(b.origin, [-0.5, 0.0, 1.0]);
    /// assert_eq!(b.dims, [4, 1, 1]);
    /// ```
    pub fn covering(lo: [f64; 3], hi: [f64; 3], voxel: f64) -> Result<VoxelBox> {
        if !(voxel.is_finite() && voxel > 0.0) {
            return Err(Error::OutOfRange {
                name: "voxel",
                message: format!("expected a finite number > 0, got {voxel}"),
            });
        }
        let inv = 1.0 / voxel;
        let mut base = [0i64; 3];
        let mut dims = [0usize; 3];
        let mut total = 1.0f64;
        for c in 0..3 {
            let (a, b) = (lo[c] * inv, hi[c] * inv);
            if !(a.is_finite() && b.is_finite() && a.abs() < 1e15 && b.abs() < 1e15) {
                return Err(Error::OutOfRange {
                    name: "voxel",
                    message: format!(
                        "the workspace box [{lo:?}, {hi:?}] is not finite or spans more than \
                         1e15 voxels of {voxel}"
                    ),
                });
            }
            base[c] = floor_i64(a);
            let d = floor_i64(b) - base[c] + 1;
            total *= d as f64;
            if total > (1u64 << 40) as f64 {
                return Err(Error::OutOfRange {
                    name: "voxel",
                    message: format!(
                        "a voxel of {voxel} over the workspace box [{lo:?}, {hi:?}] needs more \
                         than 2^40 voxels; use a larger voxel"
                    ),
                });
            }
            dims[c] = d as usize;
        }
        Ok(VoxelBox::from_base(base, voxel, dims))
    }

    /// The box of `dims` voxels whose voxel (0, 0, 0) is lattice voxel `base`:
    /// the integers a map carries (from [`VoxelBox::covering`] or a cropped
    /// map's `frame`), taken as they are, without going through coordinates.
    ///
    /// # Errors
    /// `voxel` not a finite number > 0, a dimension of 0, more than 2⁴⁰
    /// voxels, or a lattice index beyond ±10¹⁵ (as [`VoxelBox::covering`]
    /// allows).
    ///
    /// # Examples
    /// ```
    /// use arm5dof::workspace::voxel::VoxelBox;
    /// let b = VoxelBox::covering([-1.4, -19.8, -1.0], [20.8, 22.6, 4.2], 0.2).unwrap();
    /// assert_eq!(VoxelBox::from_lattice(b.base, b.dims, 0.2).unwrap(), b);
    /// ```
    pub fn from_lattice(base: [i64; 3], dims: [usize; 3], voxel: f64) -> Result<VoxelBox> {
        check_voxel(voxel)?;
        if dims.contains(&0) {
            return Err(Error::OutOfRange {
                name: "dims",
                message: format!("expected at least one voxel along every axis, got {dims:?}"),
            });
        }
        let total = dims.iter().map(|&d| d as f64).product::<f64>();
        if total > (1u64 << 40) as f64 {
            return Err(Error::OutOfRange {
                name: "dims",
                message: format!("{dims:?} voxels are more than 2^40; use a larger voxel"),
            });
        }
        const MAX_INDEX: i64 = 1_000_000_000_000_000;
        let beyond = (0..3).any(|c| {
            base[c].unsigned_abs() > MAX_INDEX as u64
                || (base[c] + dims[c] as i64).unsigned_abs() > MAX_INDEX as u64
        });
        if beyond {
            return Err(Error::OutOfRange {
                name: "base",
                message: format!(
                    "lattice indices {base:?} + {dims:?} reach beyond 1e15 voxels from the origin"
                ),
            });
        }
        Ok(VoxelBox::from_base(base, voxel, dims))
    }

    pub(crate) fn from_base(base: [i64; 3], voxel: f64, dims: [usize; 3]) -> VoxelBox {
        VoxelBox {
            origin: [
                base[0] as f64 * voxel,
                base[1] as f64 * voxel,
                base[2] as f64 * voxel,
            ],
            voxel,
            dims,
            base,
        }
    }

    /// Centre of the voxel of flat (C order) index `idx`.
    pub fn center(&self, idx: usize) -> [f64; 3] {
        let (d1, d2) = (self.dims[1], self.dims[2]);
        let ijk = [idx / (d1 * d2), (idx / d2) % d1, idx % d2];
        std::array::from_fn(|k| self.origin[k] + (ijk[k] as f64 + 0.5) * self.voxel)
    }

    /// Number of voxels.
    pub fn len(&self) -> usize {
        self.dims[0] * self.dims[1] * self.dims[2]
    }

    /// Whether the box has no voxel (never, for a box from [`VoxelBox::covering`]).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Flat (C order) index of the voxel containing `p` (`inv = 1 / voxel`),
    /// clamped into the box (points are inside it up to rounding).
    #[inline(always)]
    pub(crate) fn index(&self, p: &[f64; 3], inv: f64) -> usize {
        self.index_checked(p, inv).0
    }

    /// [`VoxelBox::index`] and whether `p` lies in the box (unclamped).
    #[inline(always)]
    pub(crate) fn index_checked(&self, p: &[f64; 3], inv: f64) -> (usize, bool) {
        let mut ijk = [0usize; 3];
        let mut inside = true;
        for c in 0..3 {
            let i = floor_i64(p[c] * inv) - self.base[c];
            let top = self.dims[c] as i64 - 1;
            inside &= 0 <= i && i <= top;
            ijk[c] = i.clamp(0, top) as usize;
        }
        (
            (ijk[0] * self.dims[1] + ijk[1]) * self.dims[2] + ijk[2],
            inside,
        )
    }
}

/// [`VoxelBox::index_checked`] of points, `L` at a time in `f64` arithmetic (exact:
/// the floors are integers below 2^53 and so is every index of a box of at most
/// 2^40 voxels): input rows `(x, y, z)`, output rows `(index, inside)` with
/// `inside` 1.0 or 0.0.
pub(crate) struct VoxelIndex<'a>(pub(crate) &'a VoxelBox, pub(crate) f64);

impl VoxelIndex<'_> {
    /// Voxel index and insideness of point `p` as two `f64`.
    #[inline(always)]
    pub(crate) fn one(&self, p: [f64; 3]) -> (f64, f64) {
        let mut o = [0.0; 2];
        self.lanes::<1>(&p, &mut o);
        (o[0], o[1])
    }

    /// Points `pos` (`L` rows of 3) into `out` (`L` rows of 2).
    #[inline(always)]
    #[allow(clippy::needless_range_loop)]
    pub(crate) fn lanes<const L: usize>(&self, pos: &[f64], out: &mut [f64]) {
        let (pos, out) = (&pos[..3 * L], &mut out[..2 * L]);
        let mut p = [[0.0; L]; 3];
        for l in 0..L {
            for c in 0..3 {
                p[c][l] = pos[3 * l + c];
            }
        }
        let (idx, inside) = self.soa(&p);
        for l in 0..L {
            out[2 * l] = idx[l];
            out[2 * l + 1] = inside[l];
        }
    }

    /// Points `p` (one array per coordinate) to their indices and insideness.
    #[inline(always)]
    #[allow(clippy::needless_range_loop)]
    pub(crate) fn soa<const L: usize>(&self, p: &[[f64; L]; 3]) -> ([f64; L], [f64; L]) {
        let (b, inv) = (self.0, self.1);
        // Index loops, no closures or iterator adapters: see `trig::sincos_lanes`.
        let mut inside = [1.0; L];
        let mut ijk = [[0.0; L]; 3];
        for c in 0..3 {
            let (base, top) = (b.base[c] as f64, (b.dims[c] - 1) as f64);
            for l in 0..L {
                let i = (p[c][l] * inv).floor() - base;
                // Selects, not `max`/`min` with their NaN rule (`i` is finite):
                // one instruction each.
                let lo = if i < 0.0 { 0.0 } else { i };
                let cl = if lo > top { top } else { lo };
                inside[l] = if cl == i { inside[l] } else { 0.0 };
                ijk[c][l] = cl;
            }
        }
        let (d1, d2) = (b.dims[1] as f64, b.dims[2] as f64);
        let mut idx = [0.0; L];
        for l in 0..L {
            idx[l] = (ijk[0][l] * d1 + ijk[1][l]) * d2 + ijk[2][l];
        }
        (idx, inside)
    }
}

impl LaneKernel for VoxelIndex<'_> {
    #[inline(always)]
    fn run<const L: usize>(&self, pos: &[f64], out: &mut [f64]) {
        let rows = (pos.len() / 3).min(out.len() / 2);
        let full = rows / L * L;
        let mut r = 0;
        while r < full {
            self.lanes::<L>(&pos[3 * r..], &mut out[2 * r..]);
            r += L;
        }
        while r < rows {
            self.lanes::<1>(&pos[3 * r..], &mut out[2 * r..]);
            r += 1;
        }
    }
}

/// `at(i)` for the indices `i` in the ranges `rows` (`len` in all).
pub(crate) fn crop<T>(
    rows: impl Iterator<Item = std::ops::Range<usize>>,
    len: usize,
    at: impl Fn(usize) -> T,
) -> Result<Vec<T>> {
    let mut v = crate::alloc::try_with_capacity(len, "reachability map")?;
    rows.for_each(|r| v.extend(r.map(&at)));
    Ok(v)
}

/// The range `(lo, hi)` (inclusive) of the voxels of a box of `d` voxels for which
/// `occupied(flat index)` holds, along each axis; `([0; 3], [0; 3])` when none is.
pub(crate) fn occupied_range(
    d: [usize; 3],
    occupied: &(impl Fn(usize) -> bool + Sync),
) -> ([usize; 3], [usize; 3]) {
    let (lo, hi) = crate::par::reduce(
        d[0],
        || (),
        |_, i| {
            let mut lo = [usize::MAX; 3];
            let mut hi = [0usize; 3];
            for j in 0..d[1] {
                for k in 0..d[2] {
                    if occupied((i * d[1] + j) * d[2] + k) {
                        for (c, v) in [i, j, k].into_iter().enumerate() {
                            lo[c] = lo[c].min(v);
                            hi[c] = hi[c].max(v);
                        }
                    }
                }
            }
            (lo, hi)
        },
        || ([usize::MAX; 3], [0; 3]),
        |(a, b), (c, e)| {
            (
                std::array::from_fn(|k| a[k].min(c[k])),
                std::array::from_fn(|k| b[k].max(e[k])),
            )
        },
    );
    if lo[0] == usize::MAX {
        ([0; 3], [0; 3])
    } else {
        (lo, hi)
    }
}
