//! The collision filter of the maps: a configuration a map samples (a grid
//! point, a random sample, an IK solution) counts only when the arm is
//! collision-free there.
//!
//! A [`Filter`] wraps the optional [`Checker`] of the `scene=` and
//! `self_collision=` arguments (`None`: every configuration counts, the maps
//! are those without collisions bit for bit) and counts the configurations it
//! removed. Each work item of a map takes a [`FreeLocal`] (the checker's
//! buffers, allocated once per item, never per configuration) and asks it at
//! the one place where the item accepts a configuration; the item's count of
//! removed configurations is added to the filter when the local is dropped.

use crate::collide::solid::{apart, intersects, signed_distance, world_center, Placed, Solid};
use crate::collide::{Checker, Scratch};
use crate::math::{dot, Pose};
use crate::workspace::Grid;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

/// The optional collision check of a map and the number of configurations it
/// removed so far.
#[derive(Debug, Default)]
pub struct Filter {
    checker: Option<Arc<Checker>>,
    removed: AtomicU64,
}

impl Filter {
    /// The filter of `checker` (`None`: keeps every configuration).
    pub fn new(checker: Option<Arc<Checker>>) -> Self {
        Filter {
            checker,
            removed: AtomicU64::new(0),
        }
    }

    /// Whether configurations are checked at all.
    pub fn is_active(&self) -> bool {
        self.checker.is_some()
    }

    /// Configurations removed so far (in collision).
    pub fn removed(&self) -> u64 {
        self.removed.load(Ordering::Relaxed)
    }

    /// The check, `None` when the filter keeps everything.
    pub fn checker(&self) -> Option<&Arc<Checker>> {
        self.checker.as_ref()
    }

    /// Counts `k` more configurations as removed (by a [`GridFilter`] of this
    /// filter's checker).
    pub fn add_removed(&self, k: u64) {
        self.removed.fetch_add(k, Ordering::Relaxed);
    }

    /// One work item's check, `None` when the filter keeps everything.
    pub fn local(&self) -> Option<FreeLocal<'_>> {
        self.checker.as_deref().map(|checker| FreeLocal {
            checker,
            scratch: checker.scratch(),
            removed: 0,
            total: &self.removed,
        })
    }
}

/// The check of one work item: the checker's buffers and the item's count of
/// removed configurations (added to its [`Filter`] on drop).
pub struct FreeLocal<'a> {
    checker: &'a Checker,
    scratch: Scratch,
    removed: u64,
    total: &'a AtomicU64,
}

impl FreeLocal<'_> {
    /// Whether the arm is collision-free at `q` (finite, one value per joint:
    /// a configuration the map generated); a configuration in collision is
    /// counted as removed.
    #[inline]
    pub fn free(&mut self, q: &[f64]) -> bool {
        let hit = self.checker.in_collision_unchecked(q, &mut self.scratch);
        self.removed += u64::from(hit);
        !hit
    }
}

impl Drop for FreeLocal<'_> {
    fn drop(&mut self) {
        self.total.fetch_add(self.removed, Ordering::Relaxed);
    }
}

/// Whether the arm is collision-free at each grid configuration `start ..
/// start + out.len()` (C order), written to `out`, in parallel; the
/// configurations of `grid` checked by `checker` (built for the grid's arm).
///
/// # Panics
/// If the range exceeds the grid (a caller bug).
pub fn grid_free_into(grid: &Grid, checker: &Arc<Checker>, start: usize, out: &mut [bool]) {
    assert!(
        start + out.len() <= grid.count(),
        "grid range out of bounds"
    );
    let filter = GridFilter::new(grid, Arc::clone(checker));
    let t = grid.tail_count;
    // chunks of whole tails, aligned to the grid's prefixes
    let chunk = t * 4096usize.div_ceil(t);
    let lead = (t - start % t) % t;
    let (head, rest) = out.split_at_mut(lead.min(out.len()));
    let mut s = filter.scratch(grid);
    fill_free(&filter, grid, start, head, &mut s);
    let first = start + head.len();
    crate::par::for_each_chunk_mut(rest, chunk, |a, part| {
        let mut s = filter.scratch(grid);
        fill_free(&filter, grid, first + a, part, &mut s);
    });
}

/// [`GridFilter::mask`] of the configurations `start .. start + out.len()`
/// into `out`.
fn fill_free(
    filter: &GridFilter,
    grid: &Grid,
    start: usize,
    out: &mut [bool],
    s: &mut GridScratch,
) {
    let t = grid.tail_count;
    let mut i = 0;
    while i < out.len() {
        let at = start + i;
        let (p, k0) = (at / t, at % t);
        let k1 = t.min(k0 + out.len() - i);
        filter.mask(grid, p, k0..k1, s);
        out[i..i + k1 - k0].copy_from_slice(&s.mask[..k1 - k0]);
        i += k1 - k0;
    }
}

/// Tail combinations per block of [`GridFilter`]'s second-level spheres.
const BLOCK: usize = 32;

/// A bounding sphere: centre (in a grid's frame `m`) and radius.
type Sphere = ([f64; 3], f64);

/// The collision filter of a [`Grid`], decided a prefix at a time where it can
/// be (the grid's split: a prefix fixes the outer joints, the tail
/// combinations the inner ones).
///
/// The link solids on frames `0 ..= m` (the *prefix bodies*) depend on the
/// prefix only: their pairs (with the obstacles and with each other) are
/// checked once per prefix, with the poses the checker computes, so a prefix
/// in contact removes all its configurations exactly as the checker would.
/// The solids on later frames (the *tail bodies*) move with the tail joints:
/// their bounding spheres over all tail combinations (and over blocks of
/// [`BLOCK`] of them) are tabulated in frame `m`, and wherever such a sphere
/// clears every obstacle and every prefix body by a margin, no configuration
/// of the prefix (or block) can touch them; the pairs of two tail bodies depend
/// on the tail only and are tabulated per combination. Every configuration not
/// decided so goes to [`Checker::in_collision_unchecked`]. The margin (far
/// above rounding) makes every shortcut conservative, so the filter keeps
/// exactly the configurations the checker finds free.
#[derive(Debug)]
pub struct GridFilter {
    checker: Arc<Checker>,
    /// Prefix joints `m` and tail combinations `t` of the grid.
    m: usize,
    t: usize,
    /// The last kinematic frame (the tool pose) to the last link frame.
    untool: Pose,
    prefix: Vec<usize>,
    prefix_scene: Vec<(usize, usize)>,
    prefix_self: Vec<(usize, usize)>,
    /// The tail bodies (indices of the checker's bodies) and their spheres:
    /// over every tail combination, and per block (block-major).
    tail: Vec<usize>,
    whole: Vec<Sphere>,
    blocks: Vec<Sphere>,
    /// Self pairs of a tail body (index into `tail`) and a prefix body.
    tail_prefix: Vec<(usize, usize)>,
    /// Per tail combination: whether a pair of two tail bodies may touch.
    tail_self: Vec<bool>,
    margin: f64,
    removed: AtomicU64,
}

/// The buffers of one work item of a [`GridFilter`].
pub struct GridScratch {
    check: Scratch,
    q: Vec<f64>,
    frames: Vec<Pose>,
    /// Prefix body poses and bounding-sphere centres (by checker body index).
    poses: Vec<Pose>,
    centers: Vec<[f64; 3]>,
    /// Whether each tail combination of the last [`GridFilter::mask`] is free.
    pub mask: Vec<bool>,
    removed: u64,
}

impl GridFilter {
    /// The filter of `checker` (built for `grid`'s arm) over `grid`.
    pub fn new(grid: &Grid, checker: Arc<Checker>) -> Self {
        let (m, t) = (grid.split, grid.tail_count);
        let chain = grid.chain();
        let jc = chain.joint_count();
        let untool = chain.tip().compose(&chain.tool()).inverse();
        let bodies = &checker.geometry().bodies;
        let (prefix, tail): (Vec<usize>, Vec<usize>) =
            (0..bodies.len()).partition(|&b| bodies[b].frame <= m);
        let obstacles = checker.scene().obstacles.len();
        let prefix_scene = prefix
            .iter()
            .flat_map(|&b| (0..obstacles).map(move |o| (b, o)))
            .collect();
        let is_tail = |b: usize| bodies[b].frame > m;
        let mut prefix_self = Vec::new();
        let mut tail_prefix = Vec::new();
        let mut tail_tail = Vec::new();
        for &(i, j) in checker.self_pairs() {
            let at = |b: usize| tail.iter().position(|&x| x == b).unwrap_or(usize::MAX);
            match (is_tail(i), is_tail(j)) {
                (false, false) => prefix_self.push((i, j)),
                (true, false) => tail_prefix.push((at(i), j)),
                (false, true) => tail_prefix.push((at(j), i)),
                (true, true) => tail_tail.push((i, j)),
            }
        }
        let margin = 1e-9 * (1.0 + chain.reach_bound());
        // The tail bodies' poses in frame m, per tail combination.
        let n = chain.dof();
        let mut q = vec![0.0; n];
        let mut frames = vec![Pose::IDENTITY; jc + 1];
        let mut rel = vec![Pose::IDENTITY; t * tail.len()];
        for k in 0..t {
            grid.config_into(k, &mut q);
            chain.frames_into(&q, &mut frames);
            frames[jc] = frames[jc].compose(&untool);
            let inv = frames[m].inverse();
            for (c, &b) in tail.iter().enumerate() {
                let f = frames[bodies[b].frame].compose(&bodies[b].origin);
                rel[k * tail.len() + c] = inv.compose(&f);
            }
        }
        let sphere = |c: usize, ks: std::ops::Range<usize>| -> Sphere {
            let placed = &bodies[tail[c]].placed;
            let pts: Vec<[f64; 3]> = ks
                .map(|k| world_center(placed, &rel[k * tail.len() + c]))
                .collect();
            bounding(&pts, placed.bound)
        };
        let whole = (0..tail.len()).map(|c| sphere(c, 0..t)).collect();
        let nb = t.div_ceil(BLOCK);
        let blocks = (0..nb)
            .flat_map(|i| (0..tail.len()).map(move |c| (i, c)))
            .map(|(i, c)| sphere(c, i * BLOCK..t.min((i + 1) * BLOCK)))
            .collect();
        let at = |b: usize| tail.iter().position(|&x| x == b).unwrap_or(0);
        let tail_self = (0..t)
            .map(|k| {
                tail_tail.iter().any(|&(i, j)| {
                    let (pi, pj) = (&rel[k * tail.len() + at(i)], &rel[k * tail.len() + at(j)]);
                    signed_distance(&bodies[i].placed, pi, &bodies[j].placed, pj) <= margin
                })
            })
            .collect();
        GridFilter {
            checker,
            m,
            t,
            untool,
            prefix,
            prefix_scene,
            prefix_self,
            tail,
            whole,
            blocks,
            tail_prefix,
            tail_self,
            margin,
            removed: AtomicU64::new(0),
        }
    }

    /// Configurations removed so far (in collision).
    pub fn removed(&self) -> u64 {
        self.removed.load(Ordering::Relaxed)
    }

    /// Buffers for one work item.
    pub fn scratch(&self, grid: &Grid) -> GridScratch {
        let k = self.checker.geometry().bodies.len();
        GridScratch {
            check: self.checker.scratch(),
            q: vec![0.0; grid.chain().dof()],
            frames: vec![Pose::IDENTITY; grid.chain().joint_count() + 1],
            poses: vec![Pose::IDENTITY; k],
            centers: vec![[0.0; 3]; k],
            mask: vec![false; self.t],
            removed: 0,
        }
    }

    /// Adds an item's count of removed configurations to the filter's.
    pub fn flush(&self, s: &mut GridScratch) {
        self.removed.fetch_add(s.removed, Ordering::Relaxed);
        s.removed = 0;
    }

    /// Whether the arm is collision-free at the configurations of prefix `p`
    /// and tail combinations `ks` of `grid` (the filter's grid): written to
    /// `s.mask[..ks.len()]`, and the others counted as removed.
    pub fn mask(&self, grid: &Grid, p: usize, ks: std::ops::Range<usize>, s: &mut GridScratch) {
        let (t, len) = (self.t, ks.len());
        if self.prefix_hit(grid, p, s) {
            s.mask[..len].fill(false);
            s.removed += len as u64;
            return;
        }
        let fm = s.frames[self.m];
        let whole = self.clear(&self.whole, &fm, s);
        let mut block = (usize::MAX, false);
        for (i, k) in ks.enumerate() {
            let clear = whole || {
                let b = k / BLOCK;
                if block.0 != b {
                    let c = self.tail.len();
                    block = (b, self.clear(&self.blocks[b * c..(b + 1) * c], &fm, s));
                }
                block.1
            };
            let free = if clear && !self.tail_self[k] {
                true
            } else {
                grid.config_into(p * t + k, &mut s.q);
                !self.checker.in_collision_unchecked(&s.q, &mut s.check)
            };
            s.mask[i] = free;
            s.removed += u64::from(!free);
        }
    }

    /// Places the prefix bodies of prefix `p` (the checker's poses: frames
    /// `0 ..= m` depend on the prefix joints only) and whether one of their
    /// pairs touches.
    fn prefix_hit(&self, grid: &Grid, p: usize, s: &mut GridScratch) -> bool {
        let chain = grid.chain();
        let jc = chain.joint_count();
        grid.config_into(p * self.t, &mut s.q);
        chain.frames_into(&s.q, &mut s.frames);
        s.frames[jc] = s.frames[jc].compose(&self.untool);
        let bodies = &self.checker.geometry().bodies;
        for &b in &self.prefix {
            let pose = s.frames[bodies[b].frame].compose(&bodies[b].origin);
            s.centers[b] = world_center(&bodies[b].placed, &pose);
            s.poses[b] = pose;
        }
        let obstacles = &self.checker.scene().obstacles;
        let touch = |a: &Placed, pa: &Pose, ca: &[f64; 3], b: &Placed, pb: &Pose, cb: &[f64; 3]| {
            !apart(a, ca, b, cb) && intersects(a, pa, b, pb)
        };
        self.prefix_scene.iter().any(|&(b, o)| {
            let ob = &obstacles[o];
            let oc = world_center(&ob.placed, &ob.world);
            touch(
                &bodies[b].placed,
                &s.poses[b],
                &s.centers[b],
                &ob.placed,
                &ob.world,
                &oc,
            )
        }) || self.prefix_self.iter().any(|&(i, j)| {
            let (bi, bj) = (&bodies[i].placed, &bodies[j].placed);
            touch(
                bi,
                &s.poses[i],
                &s.centers[i],
                bj,
                &s.poses[j],
                &s.centers[j],
            )
        })
    }

    /// Whether the tail spheres `spheres` (one per tail body, in frame `m`,
    /// placed by `fm`) clear every obstacle and every prefix body they pair
    /// with by the margin.
    fn clear(&self, spheres: &[Sphere], fm: &Pose, s: &GridScratch) -> bool {
        let bodies = &self.checker.geometry().bodies;
        let obstacles = &self.checker.scene().obstacles;
        spheres.iter().all(|(c, r)| {
            let wc = fm.apply(c);
            obstacles
                .iter()
                .all(|ob| gap(&ob.placed, &ob.world, &wc) - r > self.margin)
        }) && self.tail_prefix.iter().all(|&(c, b)| {
            let (sc, r) = &spheres[c];
            gap(&bodies[b].placed, &s.poses[b], &fm.apply(sc)) - r > self.margin
        })
    }
}

/// A lower bound on the distance from point `c` to solid `p` placed at `at`
/// (negative inside): exact for half-spaces, spheres, capsules and boxes, the
/// bounding sphere's for the rest.
fn gap(p: &Placed, at: &Pose, c: &[f64; 3]) -> f64 {
    match &p.solid {
        Solid::HalfSpace { normal, offset } => dot(normal, c) - offset,
        Solid::Sphere { radius } => dist(&at.translation, c) - radius,
        Solid::Capsule { half, radius } => {
            let (a, b) = (at.apply(&[0.0, 0.0, -half]), at.apply(&[0.0, 0.0, *half]));
            crate::collide::solid::segment_distance(&a, &b, c, c) - radius
        }
        Solid::Shape(s) => match s.as_cuboid() {
            Some(cube) => {
                let h = cube.half_extents;
                let l = at.rotate_inv(&[
                    c[0] - at.translation[0],
                    c[1] - at.translation[1],
                    c[2] - at.translation[2],
                ]);
                let out = [
                    (l[0].abs() - h.x).max(0.0),
                    (l[1].abs() - h.y).max(0.0),
                    (l[2].abs() - h.z).max(0.0),
                ];
                // inside: a lower bound of 0 is enough (the sphere then meets it)
                dot(&out, &out).sqrt()
            }
            None => dist(&world_center(p, at), c) - p.bound,
        },
    }
}

fn dist(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    let d = [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    dot(&d, &d).sqrt()
}

/// A sphere about `pts` (the centre of their box), grown by `bound`.
fn bounding(pts: &[[f64; 3]], bound: f64) -> Sphere {
    let (lo, hi) = pts
        .iter()
        .fold(crate::math::EMPTY_BOX, crate::math::box_include);
    let c = [
        0.5 * (lo[0] + hi[0]),
        0.5 * (lo[1] + hi[1]),
        0.5 * (lo[2] + hi[2]),
    ];
    let r = pts.iter().map(|p| dist(p, &c)).fold(0.0, f64::max);
    (c, r + bound)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collide::{LinkGeometry, MeshMode, Scene};
    use crate::model::urdf::shapes::Shape;
    use crate::model::Chain;

    /// A planar 3R arm along x (links of length 1) with a capsule of radius `r`
    /// on each link, checked against itself and `scene`.
    fn checker(r: f64, scene: Scene) -> (Chain, Arc<Checker>) {
        let (chain, info) = crate::collide::tests::planar_within(r, 3.0);
        let chain = (*chain).clone();
        let g = LinkGeometry::new(&info, 4, MeshMode::Hull, u64::MAX).unwrap();
        let c = Checker::new(
            Arc::new(chain.clone()),
            Arc::new(g),
            Arc::new(scene),
            true,
            &[],
        );
        (chain, Arc::new(c))
    }

    #[test]
    fn grid_filter_keeps_exactly_what_the_checker_finds_free() {
        let mut scene = Scene::default();
        scene.add_halfspace([0.0, 1.0, 0.0], -2.2).unwrap();
        let mut p = Pose::IDENTITY;
        p.translation = [1.5, 1.5, 0.0];
        let size = [0.6, 0.4, 0.5];
        scene.add_primitive(&Shape::Box { size }, p).unwrap();
        p.translation = [-2.0, 0.5, 0.0];
        scene
            .add_primitive(&Shape::Sphere { radius: 0.3 }, p)
            .unwrap();
        let (chain, c) = checker(0.1, scene);
        // 27 values a joint: a tail of the last two joints, a prefix of one
        let grid = Grid::new(&chain, &[0.23; 3], false).unwrap();
        assert!(grid.split == 1 && grid.tail_count > 1);
        let mut got = vec![false; grid.count()];
        grid_free_into(&grid, &c, 0, &mut got);
        let mut s = c.scratch();
        let mut q = vec![0.0; 3];
        let want: Vec<bool> = (0..grid.count())
            .map(|i| {
                grid.config_into(i, &mut q);
                !c.in_collision_unchecked(&q, &mut s)
            })
            .collect();
        assert_eq!(got, want);
        let free = want.iter().filter(|&&f| f).count();
        assert!(0 < free && free < want.len(), "{free} of {}", want.len());
        // a range that starts and ends inside prefixes
        let (a, b) = (grid.tail_count / 3, grid.count() - 7);
        let mut part = vec![false; b - a];
        grid_free_into(&grid, &c, a, &mut part);
        assert_eq!(part, want[a..b]);
    }
}
