//! Capability maps: for every voxel, which of a set of unit directions the tool's
//! approach axis reaches there (Zacharias, Borst & Hirzinger, "Capturing robot
//! workspace structure: representing robot capabilities", IROS 2007).
//!
//! A map is one bit per voxel × direction, `words` `u64` per voxel (direction `j`
//! is bit `j % 64` of word `j / 64`), over a [`VoxelBox`]. Bits merge by OR, so a
//! map split into pieces (grid ranges, sample ranges, voxel blocks) and merged
//! equals the map computed in one go, bit for bit.
//!
//! * [`CapAccumulator::add_grid`] and [`CapAccumulator::add_samples`] bin the
//!   tool position and approach axis of grid or random configurations (a lower
//!   bound of the capability: every set bit is reached by a configuration in the
//!   limits);
//! * [`CapAccumulator::add_ik`] checks every voxel centre × direction with the
//!   bounded IK, position and approach axis constrained, roll about the approach
//!   axis free (the method of Zacharias et al. and of ROS's Reuleaux).
//!
//! A direction is binned to the nearest direction of the set (largest dot product,
//! ties to the lowest index), found exactly through a cube-map table of
//! candidates ([`Directions::nearest`]).

use super::free::{Filter, GridFilter};
use super::sampling::{for_block_samples, SAMPLE_BLOCK};
use super::voxel::VoxelBox;
use super::Grid;
use crate::collide::Checker;
use crate::error::{Error, Result};
use crate::ik::{IkOptions, Target};
use crate::math::{cross, Pose};
use crate::model::Chain;
use buckets::Buckets;
use std::sync::Arc;
use std::time::Instant;

pub use fill::{INTERIOR_RESTARTS, RIM_RESTARTS, WARM_ITER, WARM_STARTS};

mod buckets;
mod fill;

/// Neighbours per direction of [`Directions::neighbours`].
pub const NEIGHBOURS: usize = 6;
/// Largest number of directions of a set.
pub const MAX_DIRECTIONS: usize = 20_000;
/// Largest cube-map resolution (cells per face edge).
const MAX_CELLS: usize = 128;
/// Extra angle (radians) on the candidate radius, far above `acos` rounding.
const CANDIDATE_MARGIN: f64 = 1e-6;
/// Cube-map cells per direction spacing `√(4π/D)` along a face edge: fine enough
/// that most cells have a single candidate (no dot product at all).
const CELLS_PER_SPACING: f64 = 16.0;

#[inline(always)]
fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn normalized(v: [f64; 3]) -> [f64; 3] {
    let n = dot(&v, &v).sqrt();
    [v[0] / n, v[1] / n, v[2] / n]
}

/// A set of unit directions with an exact nearest-direction lookup.
///
/// The lookup divides the sphere into the cells of a cube map (gnomonic
/// projection onto the faces of the cube, `cells × cells` per face). A cell whose
/// centre `c` is within angle `a0` of its nearest direction and whose corners are
/// within `r` of `c` lies in the cap of radius `r` around `c`; the nearest
/// direction of any `d` in it is within `a0 + 2r` of `c` (triangle inequality), so
/// the directions within that angle are the cell's candidates and the largest dot
/// product among them is the largest over the whole set. Building the table and
/// the neighbour graph searches only the directions near each query
/// (a grid of cubes, `buckets.rs`), so both take time about linear in the
/// number of directions.
#[derive(Debug, Clone)]
pub struct Directions {
    dirs: Vec<[f64; 3]>,
    cells: usize,
    /// Candidates of cell `c`: `cand[start[c]..start[c + 1]]`, ascending.
    start: Vec<u32>,
    cand: Vec<u32>,
    buckets: Buckets,
}

/// Face, and cell coordinates `(u, v)` in `[-1, 1]`, of direction `d` (non-zero).
#[inline(always)]
fn face_uv(d: &[f64; 3]) -> (usize, f64, f64) {
    let (ax, ay, az) = (d[0].abs(), d[1].abs(), d[2].abs());
    let (c, m) = if ax >= ay && ax >= az {
        (0, ax)
    } else if ay >= az {
        (1, ay)
    } else {
        (2, az)
    };
    let inv = 1.0 / m;
    let (a, b) = ((c + 1) % 3, (c + 2) % 3);
    (2 * c + (d[c] < 0.0) as usize, d[a] * inv, d[b] * inv)
}

/// The direction at face coordinates `(u, v)` of `face` (not normalised).
fn face_point(face: usize, u: f64, v: f64) -> [f64; 3] {
    let c = face / 2;
    let mut p = [0.0; 3];
    p[c] = if face % 2 == 1 { -1.0 } else { 1.0 };
    p[(c + 1) % 3] = u;
    p[(c + 2) % 3] = v;
    p
}

fn angle(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    dot(a, b).clamp(-1.0, 1.0).acos()
}

impl Directions {
    /// `count` near-uniform directions of the Fibonacci lattice: `z_i = 1 − (2i+1)/D`,
    /// azimuth `i·π(3 − √5)` (the golden angle; Swinbank & Purser, "Fibonacci grids",
    /// Q. J. R. Meteorol. Soc. 132, 2006).
    ///
    /// # Errors
    /// `count` of 0 or more than [`MAX_DIRECTIONS`].
    ///
    /// # Examples
    /// ```
    /// use arm5dof::workspace::capability::Directions;
    /// let d = Directions::fibonacci(200).unwrap();
    /// assert_eq!(d.len(), 200);
    /// assert_eq!(d.nearest(&[0.0, 0.0, 1.0]), 0);
    /// ```
    pub fn fibonacci(count: usize) -> Result<Directions> {
        check_count(count)?;
        let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
        let dirs = (0..count)
            .map(|i| {
                let z = 1.0 - (2 * i + 1) as f64 / count as f64;
                let r = (1.0 - z * z).max(0.0).sqrt();
                let (s, c) = (i as f64 * golden).sin_cos();
                [r * c, r * s, z]
            })
            .collect();
        Ok(Directions::build(dirs))
    }

    /// A set of explicit directions, each normalised (unless already unit to
    /// rounding).
    ///
    /// # Errors
    /// An empty set, more than [`MAX_DIRECTIONS`], or a direction that is not
    /// finite or has a norm outside `[1 − 1e-6, 1 + 1e-6]`.
    pub fn new(dirs: &[[f64; 3]]) -> Result<Directions> {
        check_count(dirs.len())?;
        for (i, d) in dirs.iter().enumerate() {
            let n = dot(d, d).sqrt();
            if !(n.is_finite() && (n - 1.0).abs() <= 1e-6) {
                return Err(Error::OutOfRange {
                    name: "directions",
                    message: format!("row {i}: expected a unit vector, got {d:?} (norm {n})"),
                });
            }
        }
        // Vectors already unit to rounding are kept bit for bit.
        let unit = |d: &[f64; 3]| {
            if (dot(d, d) - 1.0).abs() <= 1e-15 {
                *d
            } else {
                normalized(*d)
            }
        };
        Ok(Directions::build(dirs.iter().map(unit).collect()))
    }

    fn build(dirs: Vec<[f64; 3]>) -> Directions {
        let buckets = Buckets::new(&dirs);
        let spacing = (4.0 * std::f64::consts::PI / dirs.len() as f64).sqrt();
        let cells = ((CELLS_PER_SPACING / spacing).ceil() as usize).clamp(2, MAX_CELLS);
        let h = 2.0 / cells as f64;
        let mut lists: Vec<Vec<u32>> = vec![Vec::new(); 6 * cells * cells];
        crate::par::fill(&mut lists, |cell| {
            let face = cell / (cells * cells);
            let (i, j) = ((cell / cells) % cells, cell % cells);
            let (u0, v0) = (-1.0 + i as f64 * h, -1.0 + j as f64 * h);
            let c = normalized(face_point(face, u0 + 0.5 * h, v0 + 0.5 * h));
            let r = [(0.0, 0.0), (h, 0.0), (0.0, h), (h, h)]
                .iter()
                .map(|(du, dv)| angle(&c, &normalized(face_point(face, u0 + du, v0 + dv))))
                .fold(0.0, f64::max);
            let best = buckets.best_dot(&dirs, &c);
            let lim = best.clamp(-1.0, 1.0).acos() + 2.0 * r + CANDIDATE_MARGIN;
            let (min_dot, chord) = if lim >= std::f64::consts::PI {
                (f64::NEG_INFINITY, 2.0)
            } else {
                // Every direction with a dot product >= cos(lim) is within the
                // chord of `lim` (a little more for rounding).
                (lim.cos(), 2.0 * (0.5 * lim).sin() + 1e-9)
            };
            buckets.at_least(&dirs, &c, chord, min_dot)
        });
        let mut start = Vec::with_capacity(lists.len() + 1);
        let mut cand = Vec::new();
        start.push(0);
        for l in lists {
            cand.extend(l);
            start.push(cand.len() as u32);
        }
        Directions {
            dirs,
            cells,
            start,
            cand,
            buckets,
        }
    }

    /// Number of directions.
    pub fn len(&self) -> usize {
        self.dirs.len()
    }

    /// Whether the set is empty (never: constructors reject it).
    pub fn is_empty(&self) -> bool {
        self.dirs.is_empty()
    }

    /// The unit directions.
    pub fn as_slice(&self) -> &[[f64; 3]] {
        &self.dirs
    }

    /// Index of the direction with the largest dot product with `d` (any non-zero
    /// vector), the lowest index on ties: the same as a search over every
    /// direction.
    #[inline(always)]
    pub fn nearest(&self, d: &[f64; 3]) -> usize {
        let (face, u, v) = face_uv(d);
        let n = self.cells;
        let cell_of = |x: f64| (((x + 1.0) * 0.5 * n as f64) as usize).min(n - 1);
        let cell = (face * n + cell_of(u)) * n + cell_of(v);
        let (a, b) = (self.start[cell] as usize, self.start[cell + 1] as usize);
        let mut best = self.cand[a] as usize;
        if b == a + 1 {
            return best;
        }
        let mut best_dot = dot(d, &self.dirs[best]);
        for &k in &self.cand[a + 1..b] {
            let x = dot(d, &self.dirs[k as usize]);
            if x > best_dot {
                best_dot = x;
                best = k as usize;
            }
        }
        best
    }
}

impl Directions {
    /// [`Directions::nearest`] of every row of `vectors` (row-major `(N, 3)`,
    /// non-zero rows), in parallel.
    ///
    /// # Errors
    /// [`Error::OutOfMemory`] when the output cannot be allocated.
    pub fn nearest_batch(&self, vectors: &[f64]) -> Result<Vec<i64>> {
        let mut out = crate::alloc::try_filled(vectors.len() / 3, 0i64, "nearest directions")?;
        crate::par::fill(&mut out, |r| {
            let c = &vectors[3 * r..3 * r + 3];
            self.nearest(&[c[0], c[1], c[2]]) as i64
        });
        Ok(out)
    }
}

impl Directions {
    /// The [`NEIGHBOURS`] nearest other directions of every direction, nearest
    /// first (fewer when the set is smaller); ties to the lower index.
    pub fn neighbours(&self) -> Vec<Vec<u32>> {
        let d = &self.dirs;
        let mut out = vec![Vec::new(); d.len()];
        crate::par::fill(&mut out, |j| {
            let mut others = self.buckets.near(d, j, NEIGHBOURS);
            // Nearest first; ties to the lower index (a total order).
            let closer = |a: &u32, b: &u32| {
                dot(&d[j], &d[*b as usize])
                    .total_cmp(&dot(&d[j], &d[*a as usize]))
                    .then(a.cmp(b))
            };
            if others.len() > NEIGHBOURS {
                others.select_nth_unstable_by(NEIGHBOURS, closer);
                others.truncate(NEIGHBOURS);
            }
            others.sort_by(closer);
            others
        });
        out
    }

    /// Every direction once, breadth first over [`Directions::neighbours`] from
    /// direction 0 (then from the lowest unvisited, should the graph split).
    pub fn breadth_first(&self) -> Vec<usize> {
        let nbrs = self.neighbours();
        let mut seen = vec![false; self.len()];
        let mut order = Vec::with_capacity(self.len());
        for root in 0..self.len() {
            if seen[root] {
                continue;
            }
            seen[root] = true;
            let mut queue = std::collections::VecDeque::from([root]);
            while let Some(j) = queue.pop_front() {
                order.push(j);
                for &k in &nbrs[j] {
                    if !std::mem::replace(&mut seen[k as usize], true) {
                        queue.push_back(k as usize);
                    }
                }
            }
        }
        order
    }
}

/// Checks the size of a direction set: 1 to [`MAX_DIRECTIONS`].
///
/// # Errors
/// Any other count, naming `directions`.
pub fn check_count(count: usize) -> Result<()> {
    if count == 0 || count > MAX_DIRECTIONS {
        return Err(Error::OutOfRange {
            name: "directions",
            message: format!("expected 1 to {MAX_DIRECTIONS} directions, got {count}"),
        });
    }
    Ok(())
}

/// A box that contains every tool position over the joint box of `chain` (all
/// limits finite): [`super::sampling::joint_box_bounds`] intersected with the cube
/// of half-side [`Chain::reach_bound`] around the base origin (both contain every
/// position; the cube is much the tighter for arms with joint ranges of a turn or
/// more).
///
/// # Errors
/// An infinite limit.
///
/// # Examples
/// ```
/// use arm5dof::{workspace::capability::tool_bounds, Chain};
/// let (lo, hi) = tool_bounds(&Chain::paper_arm()).unwrap();
/// assert!(hi[0] <= 218.0 && lo[2] >= -218.0);
/// ```
pub fn tool_bounds(chain: &Chain) -> Result<([f64; 3], [f64; 3])> {
    let (mut lo, mut hi) = super::sampling::joint_box_bounds(chain, 1 << 20)?;
    let r = chain.reach_bound();
    for c in 0..3 {
        lo[c] = lo[c].max(-r);
        hi[c] = hi[c].min(r);
    }
    Ok((lo, hi))
}

/// `u64` words per voxel for `directions` bits.
pub fn words_per_voxel(directions: usize) -> usize {
    directions.div_ceil(64)
}

/// Bytes a [`CapAccumulator`] over `frame` allocates: `copies` bit arrays.
pub fn capability_bytes(frame: &VoxelBox, directions: usize, copies: usize) -> u64 {
    frame.len() as u64 * words_per_voxel(directions) as u64 * 8 * copies as u64
}

/// A rotation whose axis `axis` (0 = x, 1 = y, 2 = z) is `sign · s` (unit `s`).
fn frame_with_axis(s: &[f64; 3], axis: usize, sign: f64) -> Pose {
    let a = [sign * s[0], sign * s[1], sign * s[2]];
    let helper = if a[0].abs() < 0.9 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    frame_from(a, normalized(cross(&helper, &a)), axis)
}

/// The rotation with column `axis` = `a` and column `axis + 1` = `b` (unit,
/// orthogonal), completed right-handed.
fn frame_from(a: [f64; 3], b: [f64; 3], axis: usize) -> Pose {
    let c = cross(&a, &b);
    let mut cols = [[0.0; 3]; 3];
    cols[axis] = a;
    cols[(axis + 1) % 3] = b;
    cols[(axis + 2) % 3] = c;
    Pose {
        x: cols[0],
        y: cols[1],
        z: cols[2],
        translation: [0.0; 3],
    }
}

/// The approach axis of the tool frame: a coordinate axis and a sign.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ApproachAxis {
    /// 0 = x, 1 = y, 2 = z.
    pub axis: usize,
    /// The negative axis.
    pub negative: bool,
}

impl ApproachAxis {
    /// The tool's z axis, the usual approach direction.
    pub const Z: ApproachAxis = ApproachAxis {
        axis: 2,
        negative: false,
    };

    /// Parses `"x"`, `"y"`, `"z"`, `"-x"`, `"-y"`, `"-z"`.
    ///
    /// # Errors
    /// Anything else.
    pub fn parse(s: &str) -> Result<ApproachAxis> {
        let (negative, rest) = match s.strip_prefix('-') {
            Some(r) => (true, r),
            None => (false, s.strip_prefix('+').unwrap_or(s)),
        };
        let axis = match rest {
            "x" => 0,
            "y" => 1,
            "z" => 2,
            _ => {
                return Err(Error::OutOfRange {
                    name: "approach_axis",
                    message: format!(
                        "expected one of 'x', 'y', 'z', '-x', '-y', '-z' (a tool frame axis), \
                         got {s:?}"
                    ),
                })
            }
        };
        Ok(ApproachAxis { axis, negative })
    }

    /// The axis of `pose` (a column of its rotation, negated if asked).
    #[inline(always)]
    fn of(&self, pose: &Pose) -> [f64; 3] {
        let c = match self.axis {
            0 => pose.x,
            1 => pose.y,
            _ => pose.z,
        };
        if self.negative {
            [-c[0], -c[1], -c[2]]
        } else {
            c
        }
    }

    fn sign(&self) -> f64 {
        if self.negative {
            -1.0
        } else {
            1.0
        }
    }

    /// The IK task mask `[x, y, z, rx, ry, rz]` (target frame) that frees the roll
    /// about this axis.
    pub fn ik_mask(&self) -> [f64; 6] {
        let mut m = [1.0; 6];
        m[3 + self.axis] = 0.0;
        m
    }

    /// The IK target at `p` whose approach axis is `s`: a pose whose column
    /// `axis` is `± s` (the other two columns any completion).
    pub fn target(&self, p: [f64; 3], s: &[f64; 3]) -> Target {
        let mut pose = frame_with_axis(s, self.axis, self.sign());
        pose.translation = p;
        Target::Pose(pose)
    }

    /// [`ApproachAxis::target`] completed with the roll of `like` (its column
    /// `axis + 1` projected onto the plane normal to `± s`), so that a solve
    /// started at `like` begins with no roll error: the roll is free, and a
    /// completion half a turn away would start the masked rotation error next
    /// to the singularity of the rotation logarithm at π.
    pub fn target_like(&self, p: [f64; 3], s: &[f64; 3], like: &Pose) -> Target {
        let sign = self.sign();
        let a = [sign * s[0], sign * s[1], sign * s[2]];
        let col = match (self.axis + 1) % 3 {
            0 => like.x,
            1 => like.y,
            _ => like.z,
        };
        let t = dot(&col, &a);
        let b = [col[0] - t * a[0], col[1] - t * a[1], col[2] - t * a[2]];
        if dot(&b, &b) < 1e-12 {
            return self.target(p, s);
        }
        let mut pose = frame_from(a, normalized(b), self.axis);
        pose.translation = p;
        Target::Pose(pose)
    }
}

/// Accumulates capability bits over ranges of configurations or voxels, in
/// memory independent of their number.
pub struct CapAccumulator {
    frame: VoxelBox,
    dirs: Directions,
    /// [`Directions::neighbours`] and [`Directions::breadth_first`], computed
    /// by the first IK call.
    graph: std::sync::OnceLock<(Vec<Vec<u32>>, Vec<usize>)>,
    axis: ApproachAxis,
    words: usize,
    locals: Vec<Vec<u64>>,
    total: u64,
    /// The caller's budget, for the IK method's scratch too.
    memory_limit: u64,
    filter: Filter,
}

impl CapAccumulator {
    /// An empty map over `frame`, with one bit array per worker thread
    /// ([`crate::par::threads`]) when `per_thread` (for
    /// [`CapAccumulator::add_grid`] and [`CapAccumulator::add_samples`]) or one
    /// (enough for [`CapAccumulator::add_ik`], which writes disjoint voxels, and
    /// for merging pieces with [`CapAccumulator::or_bits`]).
    ///
    /// # Errors
    /// [`Error::MemoryLimit`] when the bits would exceed `memory_limit` bytes
    /// (checked before allocating), [`Error::OutOfMemory`] when their
    /// allocation fails.
    ///
    /// # Examples
    /// ```
    /// use arm5dof::workspace::{capability::*, voxel::VoxelBox, Grid};
    /// let arm = arm5dof::Chain::paper_arm();
    /// let deg = std::f64::consts::PI / 180.0;
    /// let grid = Grid::new(&arm, &[10.0 * deg, 10.0, 10.0 * deg, 10.0 * deg, 10.0 * deg], false).unwrap();
    /// let (lo, hi) = grid.bounds_estimate();
    /// let frame = VoxelBox::covering(lo, hi, 10.0).unwrap();
    /// let dirs = Directions::fibonacci(100).unwrap();
    /// let mut acc = CapAccumulator::new(frame, dirs, ApproachAxis::Z, true, u64::MAX).unwrap();
    /// acc.add_grid(&grid, 0, grid.count());
    /// let bits = acc.finish();
    /// assert!(bits.iter().any(|&w| w != 0));
    /// ```
    pub fn new(
        frame: VoxelBox,
        dirs: Directions,
        axis: ApproachAxis,
        per_thread: bool,
        memory_limit: u64,
    ) -> Result<Self> {
        let copies = if per_thread {
            crate::par::threads().max(1)
        } else {
            1
        };
        let needed = capability_bytes(&frame, dirs.len(), copies);
        if needed > memory_limit {
            return Err(Error::MemoryLimit {
                what: format!(
                    "a capability map of {}x{}x{} voxels x {} directions ({copies} bit array(s))",
                    frame.dims[0],
                    frame.dims[1],
                    frame.dims[2],
                    dirs.len()
                ),
                needed,
                limit: memory_limit,
                advice: "use a larger voxel (memory grows with 1/voxel^3) or fewer directions, \
                         or raise memory_limit",
            });
        }
        let words = words_per_voxel(dirs.len());
        let len = frame.len() * words;
        let mut locals = crate::alloc::try_with_capacity(copies, "capability map bits")?;
        for _ in 0..copies {
            locals.push(crate::alloc::try_zeroed_or(len, "capability map bits")?);
        }
        Ok(CapAccumulator {
            frame,
            dirs,
            graph: std::sync::OnceLock::new(),
            axis,
            words,
            locals,
            total: 0,
            memory_limit,
            filter: Filter::default(),
        })
    }

    /// Sets from now on only the bits of configurations at which `checker`
    /// finds no contact (`None`: every configuration): grid points and samples,
    /// and the IK method's solutions (a pair whose solution collides is not
    /// claimed). The others are counted in [`CapAccumulator::removed`].
    pub fn set_filter(&mut self, checker: Option<Arc<Checker>>) {
        self.filter = Filter::new(checker);
    }

    /// Configurations (grid points, samples, IK solutions) left out so far
    /// because the arm collides there.
    pub fn removed(&self) -> u64 {
        self.filter.removed()
    }

    /// Number of configurations (or voxel × direction checks) added so far.
    pub fn total(&self) -> u64 {
        self.total
    }

    /// The voxel box.
    pub fn frame(&self) -> &VoxelBox {
        &self.frame
    }

    /// Number of directions.
    pub fn directions(&self) -> usize {
        self.dirs.len()
    }

    /// `u64` words per voxel.
    pub fn words(&self) -> usize {
        self.words
    }

    #[inline(always)]
    fn set(bits: &mut [u64], words: usize, voxel: usize, dir: usize) {
        bits[voxel * words + dir / 64] |= 1u64 << (dir % 64);
    }

    /// Bins the grid configurations `start .. end`.
    ///
    /// # Panics
    /// If `end > grid.count()` or `start > end` (a caller bug).
    pub fn add_grid(&mut self, grid: &Grid, start: usize, end: usize) {
        assert!(
            start <= end && end <= grid.count(),
            "grid range out of bounds"
        );
        let items = grid.items(start, end);
        let tail_dir = self.tail_directions(grid);
        let (frame, dirs, words) = (self.frame, &self.dirs, self.words);
        let inv = 1.0 / frame.voxel;
        let m = grid.split;
        let filter = self
            .filter
            .checker()
            .map(|c| GridFilter::new(grid, Arc::clone(c)));
        let filter = filter.as_ref();
        crate::par::for_each_local(&mut self.locals, items.count(), |it, bits| {
            let (a, b) = items.get(it);
            let mut frames = vec![Pose::IDENTITY; m + 1];
            let mut free = filter.map(|f| f.scratch(grid));
            grid.walk_prefixes(a, b, &mut frames, |frames, p, ks| {
                let f = frames[m];
                let (x, y, z, tr) = (f.x, f.y, f.z, f.translation);
                if let (Some(gf), Some(s)) = (filter, free.as_mut()) {
                    gf.mask(grid, p, ks.clone(), s);
                }
                let tail = grid.tail_pos[ks.clone()].iter().zip(&tail_dir[ks]);
                for (c, (v, u)) in tail.enumerate() {
                    if free.as_ref().is_some_and(|s| !s.mask[c]) {
                        continue;
                    }
                    // The position as Accumulator::add_grid computes it.
                    let w = [
                        x[0] * v[0] + y[0] * v[1] + z[0] * v[2] + tr[0],
                        x[1] * v[0] + y[1] * v[1] + z[1] * v[2] + tr[1],
                        x[2] * v[0] + y[2] * v[1] + z[2] * v[2] + tr[2],
                    ];
                    let d = [
                        x[0] * u[0] + y[0] * u[1] + z[0] * u[2],
                        x[1] * u[0] + y[1] * u[1] + z[1] * u[2],
                        x[2] * u[0] + y[2] * u[1] + z[2] * u[2],
                    ];
                    Self::set(bits, words, frame.index(&w, inv), dirs.nearest(&d));
                }
            });
            if let (Some(gf), Some(s)) = (filter, free.as_mut()) {
                gf.flush(s);
            }
        });
        if let Some(gf) = filter {
            self.filter.add_removed(gf.removed());
        }
        self.total += (end - start) as u64;
    }

    /// The approach axis of every tail combination, in frame `m` of the grid:
    /// `R_m(prefix 0)ᵀ · axis(T_n)` for the configuration of prefix 0 and tail `k`
    /// (configuration index `k`).
    fn tail_directions(&self, grid: &Grid) -> Vec<[f64; 3]> {
        let n = grid.chain.dof();
        let mut q = vec![0.0; n];
        let mut frames = vec![Pose::IDENTITY; grid.split + 1];
        grid.prefix_frames(0, &mut frames);
        let f = frames[grid.split];
        (0..grid.tail_count)
            .map(|k| {
                grid.config_into(k, &mut q);
                let a = self.axis.of(&grid.chain.fk_unchecked(&q));
                [dot(&f.x, &a), dot(&f.y, &a), dot(&f.z, &a)]
            })
            .collect()
    }

    /// Bins the random samples `start .. end` of `chain`'s joint box (stream
    /// `seed`, as [`super::sampling::sample_config`]); the box must have finite
    /// limits ([`super::sampling::check_sampling`]).
    pub fn add_samples(&mut self, chain: &Chain, seed: u64, start: usize, end: usize) {
        if start >= end {
            return;
        }
        let (frame, dirs, words, axis) = (self.frame, &self.dirs, self.words, self.axis);
        let inv = 1.0 / frame.voxel;
        let n = chain.dof();
        let b0 = start / SAMPLE_BLOCK;
        let b1 = end.div_ceil(SAMPLE_BLOCK);
        let filter = &self.filter;
        crate::par::for_each_local(&mut self.locals, b1 - b0, |it, bits| {
            let mut q = vec![0.0; n];
            let mut free = filter.local();
            for_block_samples(chain, seed, b0 + it, start, end, &mut q, |q| {
                if free.as_mut().is_some_and(|f| !f.free(q)) {
                    return;
                }
                let pose = chain.fk_unchecked(q);
                let idx = frame.index(&pose.translation, inv);
                Self::set(bits, words, idx, dirs.nearest(&axis.of(&pose)));
            });
        });
        self.total += (end - start) as u64;
    }

    /// Checks voxels `start .. end` (flat C-order indices of the box): every voxel
    /// centre × direction with a bounded IK solve of the position and the
    /// approach axis, the roll about it free (`opts.mask` and `opts.mask_frame`
    /// are set here; the other options are the caller's, valid; `opts.restarts`
    /// is the budget of a pair at the boundary of what was reached).
    ///
    /// The voxels are solved a row (the voxels along z at one `(i, j)`) at a
    /// time, rows in parallel, each voxel seeded from its neighbour in the row
    /// and each direction from its solved neighbour directions (see
    /// [`fill`](self::fill) for the walk and the restart budgets). A centre
    /// beyond [`Chain::reach_bound`] is provably unreachable and not solved; a
    /// voxel no neighbour seeds and whose centre the position-only IK does not
    /// reach is left empty. Every set bit comes from a converged solve inside
    /// the limits ([`CapAccumulator::ik_row`] returns the configurations). The
    /// result depends on the row only, not on how the voxels are split (a range
    /// that cuts a row solves the whole row and keeps its part).
    ///
    /// # Panics
    /// If `end` exceeds the box (a caller bug).
    ///
    /// # Errors
    /// As [`CapAccumulator::add_ik_until`].
    pub fn add_ik(
        &mut self,
        chain: &Chain,
        start: usize,
        end: usize,
        opts: &IkOptions,
    ) -> Result<()> {
        self.add_ik_until(chain, start, end, opts, None).map(|_| ())
    }

    /// [`CapAccumulator::add_ik`] whose threads take no new row once `deadline`
    /// has passed (each finishes its row, and takes at least one). Rows are
    /// taken in order, so the voxels done are `start .. returned`; the rest can
    /// be added by a later call with the same result.
    ///
    /// # Errors
    /// [`Error::MemoryLimit`] when the bits and the row scratch of every thread
    /// ([`fill::work_bytes`]) would exceed the accumulator's `memory_limit`,
    /// [`Error::OutOfMemory`] when the scratch cannot be allocated; nothing is
    /// added then.
    ///
    /// # Panics
    /// If `end` exceeds the box (a caller bug).
    pub fn add_ik_until(
        &mut self,
        chain: &Chain,
        start: usize,
        end: usize,
        opts: &IkOptions,
        deadline: Option<Instant>,
    ) -> Result<usize> {
        assert!(
            start <= end && end <= self.frame.len(),
            "voxel range out of bounds"
        );
        if start == end {
            return Ok(start);
        }
        let (nz, d) = (self.frame.dims[2], self.dirs.len());
        let threads = crate::par::threads().max(1);
        self.check_ik_scratch(chain.dof(), threads)?;
        let mut bits = std::mem::take(&mut self.locals[0]);
        let solved = self.solve_rows(chain, (start, end), opts, deadline, threads, &mut bits);
        self.locals[0] = bits;
        let taken = solved?;
        let r0 = start / nz;
        let reached = end.min((r0 + taken) * nz).max(start);
        self.total += ((reached - start) * d) as u64;
        Ok(reached)
    }

    /// Solves the rows of voxels `start .. end` on `threads` workers, each row's
    /// pairs ORed into `bits` as it is done (rows are disjoint), until `deadline`;
    /// returns the number of rows done (see [`CapAccumulator::add_ik_until`]).
    fn solve_rows(
        &self,
        chain: &Chain,
        (start, end): (usize, usize),
        opts: &IkOptions,
        deadline: Option<Instant>,
        threads: usize,
        bits: &mut [u64],
    ) -> Result<usize> {
        let (nz, words, d) = (self.frame.dims[2], self.words, self.dirs.len());
        let filler = self.filler(chain, opts);
        let (r0, r1) = (start / nz, end.div_ceil(nz));
        let mut works = crate::alloc::try_with_capacity(threads, "capability map IK scratch")?;
        for _ in 0..threads {
            // The scratch and the bits of one row.
            works.push((filler.work(&self.filter)?, vec![0u64; nz * words]));
        }
        let bits = std::sync::Mutex::new(bits);
        let late = || deadline.is_some_and(|t| Instant::now() >= t);
        let taken = crate::par::for_each_local_until(&mut works, r1 - r0, late, |i, local| {
            let (work, out) = local;
            let r = r0 + i;
            let first = r * nz;
            let (a, b) = (start.max(first) - first, end.min(first + nz) - first);
            filler.row(work, r);
            out.fill(0);
            for k in a..b {
                for j in 0..d {
                    if work.solved(k, j, d) {
                        Self::set(out, words, k, j);
                    }
                }
            }
            if out.iter().any(|&x| x != 0) {
                let mut bits = bits
                    .lock()
                    .unwrap_or_else(std::sync::PoisonError::into_inner);
                let row = &mut bits[first * words..(first + nz) * words];
                for (x, y) in row.iter_mut().zip(out.iter()) {
                    *x |= y;
                }
            }
        });
        Ok(taken)
    }

    /// Checks the bits and `threads` row scratches of the IK method for a chain
    /// of `n` joints against the budget.
    fn check_ik_scratch(&self, n: usize, threads: usize) -> Result<()> {
        let (nz, d) = (self.frame.dims[2], self.dirs.len());
        // The scratch and the output bits of one row per thread.
        let per = fill::work_bytes(nz, d, n) + (nz * self.words * 8) as u64;
        let bits = capability_bytes(&self.frame, d, self.locals.len());
        let needed = bits.saturating_add(per.saturating_mul(threads as u64));
        if needed > self.memory_limit {
            return Err(Error::MemoryLimit {
                what: format!(
                    "the IK method over rows of {nz} voxels x {d} directions \
                     ({threads} thread(s)) and its map"
                ),
                needed,
                limit: self.memory_limit,
                advice: "use a larger voxel or fewer directions, or raise memory_limit",
            });
        }
        Ok(())
    }

    fn filler<'a>(&'a self, chain: &'a Chain, opts: &IkOptions) -> fill::Fill<'a> {
        let (nbrs, order) = self
            .graph
            .get_or_init(|| (self.dirs.neighbours(), self.dirs.breadth_first()));
        fill::Fill::new(chain, self.frame, &self.dirs, nbrs, order, self.axis, opts)
    }

    /// The pairs [`CapAccumulator::add_ik`] claims in row `row` (the voxels along
    /// z at `(row / ny, row % ny)`), each as `(flat voxel index, direction,
    /// configuration)`: the configuration it found, inside the limits, whose
    /// position and approach axis meet `opts`' tolerances.
    ///
    /// # Panics
    /// If `row` is outside the box (a caller bug).
    pub fn ik_row(
        &self,
        chain: &Chain,
        row: usize,
        opts: &IkOptions,
    ) -> Result<Vec<(usize, usize, Vec<f64>)>> {
        self.check_ik_scratch(chain.dof(), 1)?;
        let filler = self.filler(chain, opts);
        let (nz, d) = (filler.row_len(), self.dirs.len());
        assert!(row * nz < self.frame.len(), "row out of bounds");
        let mut work = filler.work(&self.filter)?;
        filler.row(&mut work, row);
        let mut out = Vec::new();
        for k in 0..nz {
            for j in 0..d {
                if work.solved(k, j, d) {
                    out.push((row * nz + k, j, work.solution(k, j, d).to_vec()));
                }
            }
        }
        Ok(out)
    }

    /// ORs `bits` (the [`CapAccumulator::finish`] of another accumulator over
    /// the same box and directions: a piece of the same map) into this one;
    /// `total` is the piece's [`CapAccumulator::total`].
    ///
    /// # Errors
    /// `bits` of another length than this box's bits.
    pub fn or_bits(&mut self, bits: &[u64], total: u64) -> Result<()> {
        let first = &mut self.locals[0];
        if bits.len() != first.len() {
            return Err(Error::OutOfRange {
                name: "bits",
                message: format!(
                    "expected the {} words of a piece over the same voxels and directions, got {}",
                    first.len(),
                    bits.len()
                ),
            });
        }
        crate::par::for_each_chunk_mut(first, 1 << 16, |a, c| {
            for (x, &y) in c.iter_mut().zip(&bits[a..]) {
                *x |= y;
            }
        });
        self.total += total;
        Ok(())
    }

    /// The merged bits cropped to the voxels with a direction (to one voxel, the
    /// first, when none has one), with the cropped box: what a map keeps.
    ///
    /// # Errors
    /// [`Error::MemoryLimit`] when the merged bits and the cropped copy would
    /// exceed the accumulator's `memory_limit` (checked before the copy is
    /// allocated), [`Error::OutOfMemory`] when its allocation fails.
    pub fn finish_cropped(self) -> Result<(VoxelBox, Vec<u64>)> {
        let (frame, w, limit) = (self.frame, self.words, self.memory_limit);
        let bits = self.finish();
        let d = frame.dims;
        let occupied = |v: usize| bits[v * w..(v + 1) * w].iter().any(|&x| x != 0);
        let (lo, hi) = super::voxel::occupied_range(d, &occupied);
        let nd = [hi[0] - lo[0] + 1, hi[1] - lo[1] + 1, hi[2] - lo[2] + 1];
        let len = nd[0] * nd[1] * nd[2] * w;
        let needed = 8 * (bits.len() as u64 + len as u64);
        if needed > limit {
            return Err(Error::MemoryLimit {
                what: format!(
                    "cropping a capability map of {}x{}x{} voxels to {}x{}x{}",
                    d[0], d[1], d[2], nd[0], nd[1], nd[2]
                ),
                needed,
                limit,
                advice: "use a larger voxel or fewer directions, or raise memory_limit",
            });
        }
        let mut out = crate::alloc::try_with_capacity(len, "capability map")?;
        for i in lo[0]..=hi[0] {
            for j in lo[1]..=hi[1] {
                let row = (i * d[1] + j) * d[2];
                out.extend_from_slice(&bits[(row + lo[2]) * w..(row + hi[2] + 1) * w]);
            }
        }
        let base = std::array::from_fn(|c| frame.base[c] + lo[c] as i64);
        Ok((VoxelBox::from_base(base, frame.voxel, nd), out))
    }

    /// The merged bits, `words()` per voxel, voxels in C order over the box.
    pub fn finish(mut self) -> Vec<u64> {
        let mut locals = std::mem::take(&mut self.locals);
        let Some((first, rest)) = locals.split_first_mut() else {
            return Vec::new();
        };
        crate::par::for_each_chunk_mut(first, 1 << 16, |a, c| {
            for l in rest.iter() {
                for (x, &y) in c.iter_mut().zip(&l[a..]) {
                    *x |= y;
                }
            }
        });
        std::mem::take(first)
    }
}

#[cfg(test)]
mod tests;
