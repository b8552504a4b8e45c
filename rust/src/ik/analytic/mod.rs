//! Closed-form inverse kinematics of the chains that admit it: every branch of a
//! 6-joint arm with a decomposition ([`detect`]), and of a 7-joint arm one joint
//! of which is locked as the redundancy parameter, solved by the Paden–Kahan
//! subproblems ([`subproblems`]) as IK-Geo does (Elias & Wen 2022).
//!
//! Contract of every branch returned: each revolute joint is one of the values
//! `θ + 2πk` inside its limits (every such `k` for [`Analytic::all`]; the one
//! nearest the seed for [`Analytic::nearest`]; an unbounded joint keeps
//! `θ ∈ (−π, π]`), the configuration is polished by up to [`NEWTON_STEPS`] Newton
//! steps on the pose error (a 6 × 6 solve of the geometric Jacobian; the locked
//! joint of a 7-joint arm stays) and it meets the solve's tolerances by forward
//! kinematics of the chain itself — else it is dropped. A branch through a
//! singular subproblem (wrist or shoulder singularity: a continuum of solutions)
//! carries the continuum's representative (the free angle 0) and `singular`.

pub mod detect;
mod dispatch;
mod parallel;
mod raw;
mod spherical;
pub mod subproblems;

use self::detect::{decompose6, decompose7, pose_parts, Decomposition, Family, Kin};
pub(crate) use self::dispatch::solve_one;
pub use self::dispatch::{check_arm, check_method, complete_for_roll, ik_method};
use self::raw::RawSet;
use self::subproblems::{rot, wrap, M3, V3};
use super::solver::MAX_ROWS;
use super::{IkOptions, IkSolver, MaskFrame, Target};
use crate::error::{Error, Result};
use crate::kin::Pose;
use crate::math::rotation_log;
use crate::model::Chain;
use nalgebra::{Matrix6, Vector6};
use std::f64::consts::TAU;

/// Newton steps of the polish, at most.
pub const NEWTON_STEPS: usize = 2;

/// Which solver answers an IK call.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Method {
    /// The bounded Levenberg–Marquardt solver only.
    Numeric,
    /// The closed form only: an error for an arm without one; a target with no
    /// in-limit branch gives [`super::Reason::NoSolution`].
    Analytic,
    /// The closed form where the arm and the task allow it, the numeric solver
    /// otherwise and when no in-limit branch exists (default).
    #[default]
    Auto,
}

impl Method {
    /// `"numeric"`, `"analytic"` or `"auto"`, the names used in Python.
    pub fn as_str(self) -> &'static str {
        match self {
            Method::Numeric => "numeric",
            Method::Analytic => "analytic",
            Method::Auto => "auto",
        }
    }

    /// The method named `name`, the value of the argument `arg` (`"method"`,
    /// `"ik_method"`): the one place the names are read.
    ///
    /// # Errors
    /// Any other name, naming `arg`.
    pub fn parse(arg: &'static str, name: &str) -> Result<Self> {
        match name {
            "numeric" => Ok(Method::Numeric),
            "analytic" => Ok(Method::Analytic),
            "auto" => Ok(Method::Auto),
            other => Err(Error::OutOfRange {
                name: arg,
                message: format!("expected \"numeric\", \"analytic\" or \"auto\", got {other:?}"),
            }),
        }
    }
}

/// How the chain is solved in closed form.
#[derive(Debug, Clone, PartialEq)]
enum Structure {
    Six(Decomposition),
    /// Joint `joint` locked, the rest decomposed (`kin`: the whole chain).
    Seven {
        joint: usize,
        kin: Kin,
    },
}

/// What a closed-form solve must reach.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Task {
    /// A full tool pose.
    Pose(Pose),
    /// A tool pose whose rotation about its own axis `axis` (0, 1, 2: x, y, z) is
    /// free: a position and an approach direction.
    FreeRoll(Pose, usize),
}

impl Task {
    /// The task of `target` under `opts`, when it has a closed form: a pose
    /// target, unmasked or with every axis weighed, or masked in the target frame
    /// with every axis but one rotation axis weighed.
    pub fn of(target: &Target, opts: &IkOptions) -> Option<Task> {
        let Target::Pose(p) = target else {
            return None;
        };
        let Some(m) = &opts.mask else {
            return Some(Task::Pose(*p));
        };
        if m.iter().all(|w| *w != 0.0) {
            return Some(Task::Pose(*p));
        }
        let zeros = m.iter().filter(|w| **w == 0.0).count();
        let k = m.iter().position(|w| *w == 0.0)?;
        (zeros == 1 && k >= 3 && opts.mask_frame == MaskFrame::Target)
            .then_some(Task::FreeRoll(*p, k - 3))
    }
}

/// One verified branch.
#[derive(Debug, Clone, PartialEq)]
pub struct Branch {
    pub q: Vec<f64>,
    /// The tool pose of the branch's configuration (its FK, which verified it).
    pub tool: Pose,
    /// A representative of a continuum (see the module documentation).
    pub singular: bool,
    /// Newton steps of its polish.
    pub newton: usize,
}

/// Roll samples of a free-roll task whose free axis is not the last joint's.
const ROLL_SAMPLES: usize = 36;
/// Values of the locked joint of a 7-joint arm that [`Analytic::nearest`] tries
/// after the seed's own.
const LOCK_SAMPLES: usize = 48;
/// Values of the locked joint of a 7-joint arm that [`Analytic::all`] scans.
const LOCK_GRID: usize = 96;
/// Pose error (relative to the target's distance from the origin, plus 1) above
/// which a raw branch is dropped without a polish.
const POLISH_FROM: f64 = 1e-6;
/// A joint value this close outside a limit is put on it (radians).
const LIMIT_SLACK: f64 = 1e-9;

/// The closed-form solver of one chain, with its scratch (a solve allocates
/// nothing once the buffers have grown).
#[derive(Debug, Clone)]
pub struct Analytic {
    structure: Structure,
    /// Whether the last joint's axis is tool axis `k` through the tool point
    /// (`roll_axis[k]`): a free roll about it is a free last joint.
    roll_axis: [bool; 3],
    lower: Vec<f64>,
    upper: Vec<f64>,
    spans: Vec<f64>,
    frames: Vec<Pose>,
    jac: Vec<f64>,
    raw: RawSet,
    /// Candidates of [`Analytic::nearest_pose`]: (distance, candidate, raw branch).
    order: Vec<(f64, usize, usize)>,
    cand: Vec<[f64; 7]>,
}

impl Analytic {
    /// The closed-form solver of `chain`, or `None` when it has no decomposition
    /// (see [`detect`]).
    pub fn detect(chain: &Chain) -> Option<Analytic> {
        if !(6..=7).contains(&chain.dof()) {
            return None;
        }
        let kin = Kin::of(chain)?;
        let structure = match kin.dof() {
            6 => Structure::Six(decompose6(&kin)?),
            7 => Structure::Seven {
                joint: decompose7(&kin)?.0,
                kin: kin.clone(),
            },
            _ => return None,
        };
        let n = chain.dof();
        let mut roll_axis = [false; 3];
        if n == 6 {
            let (h, o) = (kin.h[5], kin.o[5]);
            let tol = detect::AXIS_TOL * kin.scale();
            let off = (kin.m_pos - o) - h * h.dot(&(kin.m_pos - o));
            for (k, flag) in roll_axis.iter_mut().enumerate() {
                let c = kin.m_rot.column(k).into_owned();
                *flag = c.cross(&h).norm() <= detect::AXIS_TOL && off.norm() <= tol;
            }
        }
        Some(Analytic {
            structure,
            roll_axis,
            lower: chain.lower().to_vec(),
            upper: chain.upper().to_vec(),
            spans: chain.joint_spans(),
            frames: vec![Pose::IDENTITY; n + 1],
            jac: vec![0.0; 6 * n],
            raw: RawSet::default(),
            order: Vec::with_capacity(8),
            cand: Vec::with_capacity(8),
        })
    }

    /// The decomposition's name, as `Arm.ik_method` reports it: the family
    /// ([`Family::name`]), `"reversed "` before it when it holds at the tool end,
    /// and for a 7-joint arm `"joint k locked, "` before that (k from 0).
    pub fn name(&self) -> String {
        match &self.structure {
            Structure::Six(d) => family_name(d.family, d.reversed),
            Structure::Seven { joint, kin } => {
                let d = decompose6(&kin.locked(*joint, 0.4137));
                let f = d.map_or("?".into(), |d| family_name(d.family, d.reversed));
                format!("joint {joint} locked, {f}")
            }
        }
    }

    /// The locked joint of a 7-joint arm.
    pub fn locked_joint(&self) -> Option<usize> {
        match &self.structure {
            Structure::Six(_) => None,
            Structure::Seven { joint, .. } => Some(*joint),
        }
    }

    /// Whether a free roll about tool axis `k` (0, 1, 2) is a free last joint
    /// (see [`Analytic::complete`]).
    pub fn free_roll_is_last_joint(&self, k: usize) -> bool {
        self.roll_axis.get(k).copied().unwrap_or(false)
    }

    /// Whether an empty answer proves that no in-limit configuration reaches the
    /// task (every branch enumerated): 6-joint pose tasks and free rolls about
    /// the last joint.
    pub fn complete(&self, task: &Task) -> bool {
        match (&self.structure, task) {
            (Structure::Six(_), Task::Pose(_)) => true,
            (Structure::Six(_), Task::FreeRoll(_, k)) => self.roll_axis[*k],
            _ => false,
        }
    }

    /// The branch nearest `seed` (in joint steps over [`Chain::joint_spans`]) into
    /// `q_out`; `None` when no in-limit branch meets the tolerances. A 7-joint arm
    /// tries its locked joint at the seed's value first, then at values across
    /// its range nearest first.
    pub fn nearest(
        &mut self,
        chain: &Chain,
        task: &Task,
        seed: &[f64],
        opts: &IkOptions,
        q_out: &mut [f64],
    ) -> Option<Branch> {
        match task {
            Task::Pose(p) => self.nearest_pose(chain, p, seed, opts, q_out),
            Task::FreeRoll(p, k) if self.roll_axis[*k] => {
                let n = chain.dof();
                let b = self.nearest_pose(chain, p, seed, opts, q_out)?;
                q_out[n - 1] = seed[n - 1];
                let tool = self.verified(chain, &Target::Pose(*p), opts, q_out)?;
                Some(Branch { tool, ..b })
            }
            Task::FreeRoll(p, k) => {
                let r0 = roll_of(&chain.fk_unchecked(seed), p, *k);
                (0..ROLL_SAMPLES).find_map(|i| {
                    let step = TAU / ROLL_SAMPLES as f64;
                    let s = if i % 2 == 0 { 1.0 } else { -1.0 };
                    let roll = r0 + s * step * i.div_ceil(2) as f64;
                    let pr = rolled(p, *k, roll);
                    let b = self.nearest_pose(chain, &pr, seed, opts, q_out)?;
                    let tool = self.verified(chain, &Target::Pose(*p), opts, q_out)?;
                    Some(Branch { tool, ..b })
                })
            }
        }
    }

    /// Every verified in-limit branch of the pose `p`, distinct by more than
    /// `min_distance` in some joint, nearest `seed` first. A 7-joint arm scans
    /// its locked joint over [`LOCK_GRID`] (at least `4 · samples`) values across
    /// its range and takes the branches at `samples` of the values that have any,
    /// evenly spread among them: the reachable part of the self-motion.
    pub fn all(
        &mut self,
        chain: &Chain,
        p: &Pose,
        seed: &[f64],
        opts: &IkOptions,
        samples: usize,
        min_distance: f64,
    ) -> Vec<Branch> {
        let grid = LOCK_GRID.max(samples.saturating_mul(4));
        let groups: Vec<Vec<Branch>> = self
            .lock_values(seed, grid, false)
            .into_iter()
            .map(|lock| self.branches_at(chain, p, lock, opts))
            .filter(|g| !g.is_empty())
            .collect();
        let picked: Vec<&Vec<Branch>> = if self.locked_joint().is_none() || groups.len() <= samples
        {
            groups.iter().collect()
        } else {
            (0..samples)
                .map(|k| &groups[(k * (groups.len() - 1)) / (samples - 1).max(1)])
                .collect()
        };
        let mut out: Vec<Branch> = Vec::new();
        for b in picked.into_iter().flatten() {
            let distinct = out.iter().all(|s| {
                s.q.iter()
                    .zip(&b.q)
                    .any(|(x, y)| (x - y).abs() > min_distance)
            });
            if distinct {
                out.push(b.clone());
            }
        }
        let d = |q: &[f64]| scaled_dist(&self.spans, q, seed);
        out.sort_by(|a, b| d(&a.q).total_cmp(&d(&b.q)));
        out
    }

    /// Every verified in-limit branch of pose `p` with the joint `lock` locked
    /// (6-joint arms: `None`), each at every in-limit turn.
    fn branches_at(
        &mut self,
        chain: &Chain,
        p: &Pose,
        lock: Option<(usize, f64)>,
        opts: &IkOptions,
    ) -> Vec<Branch> {
        let mut out = Vec::new();
        if !self.raw_branches(p, lock) {
            return out;
        }
        let n = chain.dof();
        let target = Target::Pose(*p);
        for b in 0..self.raw.len {
            let mut q = self.full(b, lock, n);
            let Some((newton, _)) = self.polish(chain, p, &mut q[..n], lock.map(|l| l.0)) else {
                continue;
            };
            let singular = self.raw.singular[b];
            self.expand_all(&q);
            for c in std::mem::take(&mut self.cand) {
                if let Some(tool) = self.verified(chain, &target, opts, &c[..n]) {
                    out.push(Branch {
                        q: c[..n].to_vec(),
                        tool,
                        singular,
                        newton,
                    });
                }
            }
        }
        out
    }

    fn nearest_pose(
        &mut self,
        chain: &Chain,
        p: &Pose,
        seed: &[f64],
        opts: &IkOptions,
        q_out: &mut [f64],
    ) -> Option<Branch> {
        if self.locked_joint().is_none() {
            return self.nearest_at(chain, p, None, seed, opts, q_out);
        }
        let locks = self.lock_values(seed, LOCK_SAMPLES, true);
        locks
            .into_iter()
            .find_map(|lock| self.nearest_at(chain, p, lock, seed, opts, q_out))
    }

    /// [`Analytic::nearest_pose`] with the locked joint (7-joint arms) at `lock`.
    fn nearest_at(
        &mut self,
        chain: &Chain,
        p: &Pose,
        lock: Option<(usize, f64)>,
        seed: &[f64],
        opts: &IkOptions,
        q_out: &mut [f64],
    ) -> Option<Branch> {
        let n = chain.dof();
        let target = Target::Pose(*p);
        if !self.raw_branches(p, lock) {
            return None;
        }
        // each branch at its in-limit turn nearest the seed, nearest first
        self.order.clear();
        self.cand.clear();
        for b in 0..self.raw.len {
            let q = self.full(b, lock, n);
            if let Some(c) = self.nearest_turns(&q[..n], seed) {
                let d = scaled_dist(&self.spans, &c[..n], seed);
                self.order.push((d, self.cand.len(), b));
                self.cand.push(c);
            }
        }
        self.order.sort_by(|a, b| a.0.total_cmp(&b.0));
        for k in 0..self.order.len() {
            let (_, i, b) = self.order[k];
            let mut q = self.cand[i];
            let Some((newton, mut tool)) = self.polish(chain, p, &mut q[..n], lock.map(|l| l.0))
            else {
                continue;
            };
            if self.clamp(&mut q[..n]) {
                tool = chain.fk_unchecked(&q[..n]);
            }
            if self.meets(chain, &target, opts, &q[..n], &tool) {
                q_out.copy_from_slice(&q[..n]);
                return Some(Branch {
                    q: Vec::new(),
                    tool,
                    singular: self.raw.singular[b],
                    newton,
                });
            }
        }
        None
    }

    /// The locked joint's values to try: `None` for a 6-joint arm; else the
    /// seed's value (`nearest`) then `count` values across the range, nearest the
    /// seed first (`nearest`), or `count` values across it (`(k + ½) / count`).
    fn lock_values(&self, seed: &[f64], count: usize, nearest: bool) -> Vec<Option<(usize, f64)>> {
        let Structure::Seven { joint, .. } = &self.structure else {
            return vec![None];
        };
        let j = *joint;
        let (lo, hi) = super::sample_box(
            crate::model::JointKind::Revolute,
            self.lower[j],
            self.upper[j],
            0.0,
        );
        let count = count.max(1);
        let mut v: Vec<f64> = (0..count)
            .map(|k| lo + (hi - lo) * (k as f64 + 0.5) / count as f64)
            .collect();
        if nearest {
            v.sort_by(|a, b| (a - seed[j]).abs().total_cmp(&(b - seed[j]).abs()));
            v.insert(0, seed[j]);
        }
        v.into_iter().map(|x| Some((j, x))).collect()
    }

    /// The raw branches of pose `p` (with joint `lock.0` at `lock.1` for a
    /// 7-joint arm) into `self.raw`; false when there are none.
    fn raw_branches(&mut self, p: &Pose, lock: Option<(usize, f64)>) -> bool {
        self.raw.clear();
        let (r, t) = pose_parts(p);
        match (&self.structure, lock) {
            (Structure::Six(d), _) => solve6(d, &r, &t, &mut self.raw),
            (Structure::Seven { kin, .. }, Some((j, v))) => {
                if let Some(d) = decompose6(&kin.locked(j, v)) {
                    solve6(&d, &r, &t, &mut self.raw);
                }
            }
            _ => {}
        }
        self.raw.len > 0
    }

    /// Raw branch `b` as a configuration of the chain (the locked value inserted).
    fn full(&self, b: usize, lock: Option<(usize, f64)>, n: usize) -> [f64; 7] {
        let mut q = [0.0; 7];
        let r = &self.raw.q[b];
        match lock {
            None => q[..6].copy_from_slice(r),
            Some((j, v)) => {
                let mut k = 0;
                for (i, qi) in q.iter_mut().enumerate().take(n) {
                    if i == j {
                        *qi = v;
                    } else {
                        *qi = r[k];
                        k += 1;
                    }
                }
            }
        }
        q
    }

    /// Per joint, the turn `q_i + 2πk` inside the limits nearest `seed_i` (the
    /// seed inside the limits); `None` when a joint has none.
    fn nearest_turns(&self, q: &[f64], seed: &[f64]) -> Option<[f64; 7]> {
        let mut out = [0.0; 7];
        for i in 0..q.len() {
            let (lo, hi) = (self.lower[i] - LIMIT_SLACK, self.upper[i] + LIMIT_SLACK);
            // the turn nearest the seed, then the nearest one inside the limits
            // (the first above `lo` or the last below `hi`)
            let mut v = q[i] + TAU * floor(0.5 + (seed[i] - q[i]) / TAU);
            if v < lo {
                v += TAU * (-floor((v - lo) / TAU));
            } else if v > hi {
                v -= TAU * (-floor((hi - v) / TAU));
            }
            if !(lo <= v && v <= hi) {
                return None;
            }
            out[i] = v.clamp(self.lower[i], self.upper[i]);
        }
        Some(out)
    }

    /// Every combination of in-limit turns of `q` into `self.cand` (an unbounded
    /// joint keeps its value).
    fn expand_all(&mut self, q: &[f64; 7]) {
        self.cand.clear();
        let n = self.lower.len();
        self.cand.push(*q);
        for i in 0..n {
            let (lo, hi) = (self.lower[i], self.upper[i]);
            let turns: Vec<f64> = if lo.is_finite() && hi.is_finite() {
                let v = wrap(q[i]);
                let k0 = ((lo - LIMIT_SLACK - v) / TAU).ceil() as i64;
                let k1 = ((hi + LIMIT_SLACK - v) / TAU).floor() as i64;
                (k0..=k1)
                    .map(|k| (v + TAU * k as f64).clamp(lo, hi))
                    .collect()
            } else {
                vec![q[i]]
            };
            let prev = std::mem::take(&mut self.cand);
            for c in &prev {
                for t in &turns {
                    let mut d = *c;
                    d[i] = *t;
                    self.cand.push(d);
                }
            }
        }
    }

    /// `q` put into the limits; whether a value changed.
    fn clamp(&self, q: &mut [f64]) -> bool {
        let mut changed = false;
        for (i, v) in q.iter_mut().enumerate() {
            let c = v.clamp(self.lower[i], self.upper[i]);
            changed |= c != *v;
            *v = c;
        }
        changed
    }

    /// The tool pose of `q` by FK when `q` is inside the limits, meets the
    /// tolerances of `target` there and passes the collision check
    /// ([`Analytic::meets`]).
    fn verified(
        &self,
        chain: &Chain,
        target: &Target,
        opts: &IkOptions,
        q: &[f64],
    ) -> Option<Pose> {
        if !chain.within_limits(q, 0.0) {
            return None;
        }
        let t = chain.fk_unchecked(q);
        self.meets(chain, target, opts, q, &t).then_some(t)
    }

    /// Whether `q`, whose tool pose by FK is `t`, is inside the limits, meets
    /// the tolerances of `target` (the numeric solver's own test,
    /// [`IkSolver::residual`]) and passes the collision check
    /// ([`IkOptions::collision_free`]): branches that collide are dropped.
    fn meets(&self, chain: &Chain, target: &Target, opts: &IkOptions, q: &[f64], t: &Pose) -> bool {
        let mut r = [0.0; MAX_ROWS];
        chain.within_limits(q, 0.0)
            && IkSolver::residual(target, opts, t, &mut r).1
            && opts.collision_free(q)
    }

    /// Up to [`NEWTON_STEPS`] Newton steps of the pose error at `q` (joint `lock`
    /// held); returns the steps taken and the tool pose of the final `q` (its
    /// FK). Stops when the error (largest difference of a position coordinate or
    /// a rotation matrix entry) is below `1e-13` relative to the arm's scale, or
    /// the Jacobian is singular; `None` (no step) when the error exceeds
    /// [`POLISH_FROM`] (a least-squares branch far from exact: Newton would not
    /// make it one).
    fn polish(
        &mut self,
        chain: &Chain,
        p: &Pose,
        q: &mut [f64],
        lock: Option<usize>,
    ) -> Option<(usize, Pose)> {
        let n = chain.dof();
        let scale = 1.0 + p.translation.iter().map(|v| v.abs()).fold(0.0, f64::max);
        let mut t = chain.fk_unchecked(q);
        for step in 0..NEWTON_STEPS {
            let gap = pose_gap(p, &t);
            if step == 0 && gap > POLISH_FROM * scale {
                return None;
            }
            if gap <= 1e-13 * scale {
                return Some((step, t));
            }
            chain.frames_into(q, &mut self.frames);
            let w = rotation_log(p, &t);
            let d = &t.translation;
            let e = Vector6::new(
                p.translation[0] - d[0],
                p.translation[1] - d[1],
                p.translation[2] - d[2],
                w[0],
                w[1],
                w[2],
            );
            chain.jacobian_from_frames(&self.frames, &mut self.jac);
            let mut j = Matrix6::zeros();
            for (c, i) in (0..n).filter(|i| Some(*i) != lock).take(6).enumerate() {
                for r in 0..6 {
                    j[(r, c)] = self.jac[r * n + i];
                }
            }
            let Some(dq) = j.lu().solve(&e) else {
                return Some((step, t));
            };
            for (c, i) in (0..n).filter(|i| Some(*i) != lock).take(6).enumerate() {
                q[i] += dq[c];
            }
            t = chain.fk_unchecked(q);
        }
        Some((NEWTON_STEPS, t))
    }
}

/// The largest difference between `a` and `b` in a position coordinate or a
/// rotation matrix entry.
fn pose_gap(a: &Pose, b: &Pose) -> f64 {
    let pairs = [
        (&a.x, &b.x),
        (&a.y, &b.y),
        (&a.z, &b.z),
        (&a.translation, &b.translation),
    ];
    let mut m = 0.0f64;
    for (u, v) in pairs {
        for k in 0..3 {
            m = m.max((u[k] - v[k]).abs());
        }
    }
    m
}

/// The raw branches of a 6-joint decomposition (the reversed chain solved for the
/// inverse target, its joints read backwards).
fn solve6(d: &Decomposition, r: &M3, p: &V3, out: &mut RawSet) {
    let (r, p) = if d.reversed {
        (r.transpose(), -(r.transpose() * p))
    } else {
        (*r, *p)
    };
    match d.family {
        Family::ThreeParallelTwoIntersecting => parallel::solve(&d.kin, &r, &p, out),
        f => spherical::solve(f, &d.kin, &r, &p, out),
    }
    if d.reversed {
        for q in out.q.iter_mut().take(out.len) {
            q.reverse();
        }
    }
}

fn family_name(f: Family, reversed: bool) -> String {
    if reversed {
        format!("reversed {}", f.name())
    } else {
        f.name().to_string()
    }
}

/// `⌊x⌋` for the finite turn counts of [`Analytic::nearest_turns`], without the
/// library call that `f64::floor` is on baseline x86-64.
fn floor(x: f64) -> f64 {
    if x.is_nan() || x.abs() >= 4.5e15 {
        return x.floor();
    }
    let t = x as i64 as f64;
    if t > x {
        t - 1.0
    } else {
        t
    }
}

fn scaled_dist(spans: &[f64], a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .zip(spans)
        .map(|((x, y), s)| ((x - y) / s).powi(2))
        .sum()
}

/// `p` turned by `roll` about its own axis `k`.
fn rolled(p: &Pose, k: usize, roll: f64) -> Pose {
    let (r, t) = pose_parts(p);
    let e = V3::ith(k, 1.0);
    let r2 = r * rot(&e, roll);
    let c = |i: usize| [r2[(0, i)], r2[(1, i)], r2[(2, i)]];
    Pose {
        x: c(0),
        y: c(1),
        z: c(2),
        translation: [t.x, t.y, t.z],
    }
}

/// The roll of `t` about `p`'s axis `k` relative to `p` (the angle of `Rpᵀ Rt`
/// about `e_k`, a projection when their `k` axes differ).
fn roll_of(t: &Pose, p: &Pose, k: usize) -> f64 {
    let (rt, _) = pose_parts(t);
    let (rp, _) = pose_parts(p);
    let m = rp.transpose() * rt;
    let e = V3::ith(k, 1.0);
    let x = raw::normal_to(&e);
    subproblems::sp1(&x, &(m * x), &e).theta[0]
}

#[cfg(test)]
mod tests;
