//! The collision check of an arm in a scene: which pairs, the per-configuration
//! yes/no and signed distance, and their batches.
//!
//! Pairs: every link solid against every obstacle, and (with self-collision)
//! every two link solids except those on the same chain frame (rigidly joined),
//! on consecutive frames (adjacent: joined by one joint) or of a disabled link
//! pair (SRDF `disable_collisions`, or the caller's). Each configuration places
//! the link frames (the kinematics' frames, the last one without the tip and
//! tool: the link frames of `Arm.link_frames`), then checks the pairs whose
//! bounding spheres meet; the yes/no stops at the first contact. The per-thread
//! [`Scratch`] holds every buffer, so nothing is allocated per configuration.
//! A batch row is computed by the same code as one configuration, so batches
//! equal single calls bit for bit.

use super::body::{LinkGeometry, Scene};
use super::solid::{apart, intersects_at, signed_distance, to_parry, world_center};
use crate::error::Result;
use crate::math::Pose;
use crate::model::Chain;
use crate::par;
use crate::watch::Shared;
use parry3d_f64::math::Pose as PPose;
use std::cell::{Cell, RefCell};
use std::sync::Arc;

/// One side of a pair: a link solid (an index of `LinkGeometry::bodies`) or an
/// obstacle (an index of `Scene::obstacles`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Part {
    Link(usize),
    Obstacle(usize),
}

/// The closest pair of a configuration: its signed distance (negative: the
/// depth of an overlap) and the pair; `None` with no pair to check.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Nearest {
    pub distance: f64,
    pub pair: Option<(Part, Part)>,
}

/// The buffers of one thread's checks.
#[derive(Debug, Clone)]
pub struct Scratch {
    frames: Vec<Pose>,
    poses: Vec<Pose>,
    centers: Vec<[f64; 3]>,
    /// Per link solid, its pose as parry's, converted when a pair first needs
    /// it in this configuration.
    parry: Vec<Cell<Option<PPose>>>,
}

/// An arm's collision check in a scene (immutable, shared by threads).
#[derive(Debug, Clone)]
pub struct Checker {
    chain: Arc<Chain>,
    geometry: Arc<LinkGeometry>,
    scene: Arc<Scene>,
    self_pairs: Vec<(usize, usize)>,
    scene_pairs: Vec<(usize, usize)>,
    /// Per obstacle, the world centre of its bounding sphere and its pose as
    /// parry's (obstacles never move).
    obstacle_centers: Vec<[f64; 3]>,
    obstacle_parry: Vec<PPose>,
    /// The last kinematic frame (the tool pose) to the last link frame.
    untool: Pose,
}

/// Whether links `a` and `b` are a disabled pair (in either order).
fn disabled(pairs: &[(String, String)], a: &str, b: &str) -> bool {
    pairs
        .iter()
        .any(|(x, y)| (x == a && y == b) || (x == b && y == a))
}

impl Checker {
    /// The check of `chain` with its link solids `geometry` in `scene`:
    /// self-collision pairs when `self_collision`, without the `disabled` link
    /// pairs.
    pub fn new(
        chain: Arc<Chain>,
        geometry: Arc<LinkGeometry>,
        scene: Arc<Scene>,
        self_collision: bool,
        disabled_pairs: &[(String, String)],
    ) -> Self {
        let b = &geometry.bodies;
        let mut self_pairs = Vec::new();
        if self_collision {
            for i in 0..b.len() {
                for j in i + 1..b.len() {
                    let (x, y) = (&b[i], &b[j]);
                    if x.frame.abs_diff(y.frame) > 1
                        && x.link != y.link
                        && !disabled(disabled_pairs, &x.link, &y.link)
                    {
                        self_pairs.push((i, j));
                    }
                }
            }
        }
        let scene_pairs = (0..b.len())
            .flat_map(|i| (0..scene.obstacles.len()).map(move |o| (i, o)))
            .collect();
        let untool = chain.tip().compose(&chain.tool()).inverse();
        let obstacle_centers = scene
            .obstacles
            .iter()
            .map(|o| world_center(&o.placed, &o.world))
            .collect();
        let obstacle_parry = scene.obstacles.iter().map(|o| to_parry(&o.world)).collect();
        Checker {
            chain,
            geometry,
            scene,
            self_pairs,
            scene_pairs,
            obstacle_centers,
            obstacle_parry,
            untool,
        }
    }

    /// The arm's number of joints (the length of a configuration).
    pub fn dof(&self) -> usize {
        self.chain.dof()
    }

    /// The link solids.
    pub fn geometry(&self) -> &LinkGeometry {
        &self.geometry
    }

    /// The scene.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The link-solid pairs checked (indices of `geometry().bodies`).
    pub fn self_pairs(&self) -> &[(usize, usize)] {
        &self.self_pairs
    }

    /// The number of pairs checked per configuration.
    pub fn pair_count(&self) -> usize {
        self.self_pairs.len() + self.scene_pairs.len()
    }

    /// Buffers for the checks of one thread.
    pub fn scratch(&self) -> Scratch {
        let k = self.geometry.bodies.len();
        Scratch {
            // one frame per joint of the full vector (mimic joints included)
            frames: vec![Pose::IDENTITY; self.chain.joint_count() + 1],
            poses: vec![Pose::IDENTITY; k],
            centers: vec![[0.0; 3]; k],
            parry: vec![Cell::new(None); k],
        }
    }

    /// Sizes `s` for this check (its buffers kept, so a thread that checks
    /// several arms allocates only when one needs more).
    fn fit(&self, s: &mut Scratch) {
        s.frames
            .resize(self.chain.joint_count() + 1, Pose::IDENTITY);
        let k = self.geometry.bodies.len();
        s.poses.resize(k, Pose::IDENTITY);
        s.centers.resize(k, [0.0; 3]);
        s.parry.resize(k, Cell::new(None));
    }

    /// [`Checker::in_collision_unchecked`] with this thread's own scratch: the
    /// check of callers that hold none (the IK solvers' acceptance of a
    /// solution); allocates only on a thread's first call.
    pub fn collides(&self, q: &[f64]) -> bool {
        THREAD_SCRATCH.with(|s| match s.try_borrow_mut() {
            Ok(mut s) => {
                self.fit(&mut s);
                self.in_collision_unchecked(q, &mut s)
            }
            // re-entered (a check inside a check): a scratch of its own
            Err(_) => self.in_collision_unchecked(q, &mut self.scratch()),
        })
    }

    /// Places every link solid at configuration `q` (finite, of the arm's length).
    #[inline]
    fn place(&self, q: &[f64], s: &mut Scratch) {
        self.chain.frames_into(q, &mut s.frames);
        let n = self.chain.joint_count();
        s.frames[n] = s.frames[n].compose(&self.untool);
        for (k, body) in self.geometry.bodies.iter().enumerate() {
            let p = s.frames[body.frame].compose(&body.origin);
            s.centers[k] = world_center(&body.placed, &p);
            s.poses[k] = p;
            s.parry[k].set(None);
        }
    }

    /// Whether self pair `(i, j)` touches (link solids placed).
    #[inline]
    fn self_hit(&self, s: &Scratch, (i, j): (usize, usize)) -> bool {
        let b = &self.geometry.bodies;
        !apart(&b[i].placed, &s.centers[i], &b[j].placed, &s.centers[j])
            && intersects_at(
                &b[i].placed,
                &s.poses[i],
                || s.parry_pose(i),
                &b[j].placed,
                &s.poses[j],
                || s.parry_pose(j),
            )
    }

    /// Whether link solid `i` touches obstacle `o` (link solids placed).
    #[inline]
    fn scene_hit(&self, s: &Scratch, (i, o): (usize, usize)) -> bool {
        let (b, ob) = (&self.geometry.bodies[i], &self.scene.obstacles[o]);
        !apart(
            &b.placed,
            &s.centers[i],
            &ob.placed,
            &self.obstacle_centers[o],
        ) && intersects_at(
            &b.placed,
            &s.poses[i],
            || s.parry_pose(i),
            &ob.placed,
            &ob.world,
            || self.obstacle_parry[o],
        )
    }

    /// Whether configuration `q` (checked by the caller: finite, one value per
    /// joint) has a pair in contact.
    pub fn in_collision_unchecked(&self, q: &[f64], s: &mut Scratch) -> bool {
        self.place(q, s);
        self.scene_pairs.iter().any(|&p| self.scene_hit(s, p))
            || self.self_pairs.iter().any(|&p| self.self_hit(s, p))
    }

    /// Whether configuration `q` has a pair in contact.
    ///
    /// # Errors
    /// `q` of the wrong length or with a non-finite value.
    pub fn in_collision(&self, q: &[f64], s: &mut Scratch) -> Result<bool> {
        self.chain.check_config(q, "q")?;
        Ok(self.in_collision_unchecked(q, s))
    }

    /// Per self pair, whether it is in contact at `q` (written to `out`, one per
    /// [`Checker::self_pairs`]).
    pub fn self_contacts_unchecked(&self, q: &[f64], s: &mut Scratch, out: &mut [bool]) {
        self.place(q, s);
        for (o, &p) in out.iter_mut().zip(&self.self_pairs) {
            *o = self.self_hit(s, p);
        }
    }

    /// The closest pair at `q` (checked by the caller). Pairs whose bounding
    /// spheres are farther apart than the best distance so far are skipped.
    pub fn nearest_unchecked(&self, q: &[f64], s: &mut Scratch) -> Nearest {
        self.place(q, s);
        let mut best = Nearest {
            distance: f64::INFINITY,
            pair: None,
        };
        let b = &self.geometry.bodies;
        let mut consider = |gap: f64, d: &dyn Fn() -> f64, pair: (Part, Part)| {
            if gap < best.distance {
                let d = d();
                if d < best.distance || best.pair.is_none() {
                    best = Nearest {
                        distance: d,
                        pair: Some(pair),
                    };
                }
            }
        };
        for &(i, o) in &self.scene_pairs {
            let ob = &self.scene.obstacles[o];
            let gap = bound_gap(
                &b[i].placed,
                &s.centers[i],
                &ob.placed,
                &self.obstacle_centers[o],
            );
            let d = || signed_distance(&b[i].placed, &s.poses[i], &ob.placed, &ob.world);
            consider(gap, &d, (Part::Link(i), Part::Obstacle(o)));
        }
        for &(i, j) in &self.self_pairs {
            let gap = bound_gap(&b[i].placed, &s.centers[i], &b[j].placed, &s.centers[j]);
            let d = || signed_distance(&b[i].placed, &s.poses[i], &b[j].placed, &s.poses[j]);
            consider(gap, &d, (Part::Link(i), Part::Link(j)));
        }
        best
    }

    /// [`Checker::in_collision_unchecked`] of every row of the row-major batch
    /// `qs` into `out`, in parallel, each row counted in `shared` and the work
    /// stopped by it (rows not reached are left as they were).
    ///
    /// # Errors
    /// A row of the wrong length or with a non-finite value (nothing computed).
    pub fn in_collision_batch(&self, qs: &[f64], out: &mut [bool], shared: &Shared) -> Result<()> {
        self.batch(qs, out, 1, shared, |q, s, o| {
            o[0] = self.in_collision_unchecked(q, s)
        })
    }

    /// [`Checker::nearest_unchecked`] of every row of `qs` into `out`, as
    /// [`Checker::in_collision_batch`].
    ///
    /// # Errors
    /// As [`Checker::in_collision_batch`].
    pub fn nearest_batch(&self, qs: &[f64], out: &mut [Nearest], shared: &Shared) -> Result<()> {
        self.batch(qs, out, 1, shared, |q, s, o| {
            o[0] = self.nearest_unchecked(q, s)
        })
    }

    /// [`Checker::self_contacts_unchecked`] of every row of `qs` into `out`
    /// (row-major, one row of [`Checker::self_pairs`] per configuration), as
    /// [`Checker::in_collision_batch`].
    ///
    /// # Errors
    /// As [`Checker::in_collision_batch`].
    pub fn self_contacts_batch(&self, qs: &[f64], out: &mut [bool], shared: &Shared) -> Result<()> {
        let p = self.self_pairs.len();
        if p == 0 {
            return Ok(());
        }
        self.batch(qs, out, p, shared, |q, s, o| {
            self.self_contacts_unchecked(q, s, o)
        })
    }

    /// `f(q, scratch, out_row)` for every row of the checked batch `qs` (`width`
    /// outputs a row), on the pool, a scratch per chunk, stopping at Ctrl-C and
    /// counting progress per row.
    fn batch<T: Send>(
        &self,
        qs: &[f64],
        out: &mut [T],
        width: usize,
        shared: &Shared,
        f: impl Fn(&[f64], &mut Scratch, &mut [T]) + Sync,
    ) -> Result<()> {
        self.chain.check_batch(qs, "q")?;
        let n = self.chain.dof();
        par::map_chunks(qs, n, out, width, |qc, oc| {
            if shared.stopped() {
                return;
            }
            let mut s = self.scratch();
            for (q, o) in qc.chunks_exact(n).zip(oc.chunks_exact_mut(width)) {
                f(q, &mut s, o);
            }
            shared.advance((qc.len() / n) as u64);
        });
        Ok(())
    }
}

impl Scratch {
    /// Link solid `k`'s pose as parry's, converted once per configuration.
    #[inline]
    fn parry_pose(&self, k: usize) -> PPose {
        let c = &self.parry[k];
        c.get().unwrap_or_else(|| {
            let p = to_parry(&self.poses[k]);
            c.set(Some(p));
            p
        })
    }
}

thread_local! {
    /// The scratch of [`Checker::collides`] on this thread.
    static THREAD_SCRATCH: RefCell<Scratch> = const {
        RefCell::new(Scratch {
            frames: Vec::new(),
            poses: Vec::new(),
            centers: Vec::new(),
            parry: Vec::new(),
        })
    };
}

/// A lower bound on the distance of two solids: the gap of their bounding
/// spheres (or a half-space's plane).
fn bound_gap(
    a: &super::solid::Placed,
    ca: &[f64; 3],
    b: &super::solid::Placed,
    cb: &[f64; 3],
) -> f64 {
    use super::solid::Solid;
    use crate::math::dot;
    if let Solid::HalfSpace { normal, offset } = &a.solid {
        return dot(normal, cb) - b.bound - offset;
    }
    if let Solid::HalfSpace { normal, offset } = &b.solid {
        return dot(normal, ca) - a.bound - offset;
    }
    let d = [ca[0] - cb[0], ca[1] - cb[1], ca[2] - cb[2]];
    dot(&d, &d).sqrt() - a.bound - b.bound
}
