//! What an IK call asks for: the target, the options and their validation.

// Index loops mirror the matrix formulas (rows × joints) and stay readable.
#![allow(clippy::needless_range_loop)]

use super::analytic::Method;
use super::solver::MAX_ROWS;
use crate::collide::Checker;
use crate::error::{Error, Result};
use crate::kin::Pose;
use crate::math::{cross, dot};
use crate::model::Chain;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// What the solver should reach.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Target {
    /// A tool position (length units): the paper's problem.
    Position([f64; 3]),
    /// A full tool pose: rotation columns and translation.
    Pose(Pose),
}

impl Target {
    /// A pose target from a row-major homogeneous 4×4 matrix.
    ///
    /// # Errors
    /// A non-finite entry, a last row other than `[0, 0, 0, 1]`, or a rotation part
    /// that is not a proper rotation (`‖RᵀR − I‖_max > 1e-6` or `det R < 0`).
    /// `name` and `row` (for batches) appear in the message.
    ///
    /// # Examples
    /// ```
    /// use arm5dof::ik::Target;
    /// let m = [1.0, 0.0, 0.0, 1.0, 0.0, 1.0, 0.0, 2.0, 0.0, 0.0, 1.0, 3.0, 0.0, 0.0, 0.0, 1.0];
    /// let t = Target::from_matrix(&m, "target", None).unwrap();
    /// assert!(matches!(t, Target::Pose(p) if p.translation == [1.0, 2.0, 3.0]));
    /// ```
    pub fn from_matrix(m: &[f64], name: &'static str, row: Option<usize>) -> Result<Self> {
        let at = || match row {
            Some(r) => format!("{name}[{r}]"),
            None => name.to_string(),
        };
        if m.len() != 16 {
            return Err(Error::BadTarget {
                at: at(),
                message: format!("expected 16 values of a 4x4 matrix, got {}", m.len()),
            });
        }
        if let Some(k) = m.iter().position(|x| !x.is_finite()) {
            let idx = match row {
                Some(r) => format!("{name}[{r}, {}, {}]", k / 4, k % 4),
                None => format!("{name}[{}, {}]", k / 4, k % 4),
            };
            return Err(Error::BadTarget {
                at: idx,
                message: format!("expected a finite number, got {}", m[k]),
            });
        }
        let bottom = [m[12], m[13], m[14], m[15]];
        if bottom != [0.0, 0.0, 0.0, 1.0] {
            return Err(Error::BadTarget {
                at: at(),
                message: format!(
                    "expected a homogeneous transform with last row [0, 0, 0, 1], got {bottom:?}"
                ),
            });
        }
        let col = |c: usize| [m[c], m[4 + c], m[8 + c]];
        let (x, y, z) = (col(0), col(1), col(2));
        let cols = [x, y, z];
        let mut dev: f64 = 0.0;
        for a in 0..3 {
            for b in 0..3 {
                let d = dot(&cols[a], &cols[b]) - if a == b { 1.0 } else { 0.0 };
                dev = dev.max(d.abs());
            }
        }
        let det = dot(&cross(&x, &y), &z);
        if dev > 1e-6 || det < 0.0 {
            return Err(Error::BadTarget {
                at: at(),
                message: format!(
                    "the upper-left 3x3 block is not a rotation matrix (max |R^T R - I| = {dev:.3e}, det = {det:.6})"
                ),
            });
        }
        Ok(Target::Pose(Pose {
            x,
            y,
            z,
            translation: col(3),
        }))
    }

    /// The target position.
    pub fn position(&self) -> [f64; 3] {
        match self {
            Target::Position(p) => *p,
            Target::Pose(p) => p.translation,
        }
    }
}

/// Tuning of the solver; [`IkOptions::default`] holds the documented defaults.
#[derive(Debug, Clone)]
pub struct IkOptions {
    /// Position tolerance, length units (> 0), applied exactly as given.
    /// [`IkOptions::default`]: `1e-9` ([`DEFAULT_TOL`]); [`IkOptions::for_chain`]:
    /// [`default_tol`] of the chain, the default of the Python calls.
    pub tol: f64,
    /// Orientation tolerance for pose targets, radians (> 0). Default `1e-9`.
    pub orientation_tol: f64,
    /// Relative step tolerance (> 0): stop when `|h_i| ≤ step_tol (1 + |q_i|)` for
    /// every joint. Default `1e-12`.
    pub step_tol: f64,
    /// Trial evaluations per attempt (≥ 1). Default 100.
    pub max_iter: usize,
    /// Restarts after a failed first attempt (see the module documentation).
    /// Default 100: with fewer, 0.05-0.07 % of random reachable poses of Puma560,
    /// Panda and LWR4 stayed unsolved (20 restarts, tolerances 1e-5).
    pub restarts: usize,
    /// Seed of the restart configurations. Default 0.
    pub seed: u64,
    /// `[w_p, w_o]`: weights of position (per length unit) and orientation (per
    /// radian) in the pose cost, each 0 or in `[1e-100, 1e100]`, not both 0.
    /// Default `[1, 1]`; must stay `[1, 1]` for position targets and when `mask`
    /// is set (the mask holds per-axis weights).
    pub weights: [f64; 2],
    /// Per-axis weights of the task `[x, y, z, rx, ry, rz]` (in the axes of
    /// `mask_frame`), each 0 or in `[1e-100, 1e100]`, not all zero; `0` frees an
    /// axis. `None` (default): the
    /// position-only cost for position targets, the chordal `weights` cost for
    /// poses. The rotation axes need a pose target. See the module documentation.
    pub mask: Option<[f64; 6]>,
    /// End the restarts of a provably unreachable target (beyond
    /// [`Chain::reach_bound`], see the module documentation) once this many
    /// attempts have ended at the same lowest cost (relative `1e-9`); `0` runs
    /// every restart. Default 0.
    pub unreachable_patience: usize,
    /// The frame whose axes `mask` weighs: [`MaskFrame::Base`] (default) or
    /// [`MaskFrame::Target`]. Without a mask every axis counts alike and the frame
    /// changes nothing.
    pub mask_frame: MaskFrame,
    /// Wall-clock budget of one solve, seconds (> 0), checked before every restart
    /// and every [`poll_stride`] iterations of an attempt: when it has run out the
    /// solve ends with the best configuration found so far (reason
    /// [`Reason::Timeout`]). A budget too long for the clock to represent (`inf`,
    /// `1e300`) never ends a solve. `None` (default): only `restarts` bounds the
    /// work, and the result is deterministic.
    pub timeout: Option<f64>,
    /// Which solver answers ([`Method`]): the closed form where the arm and the
    /// task have one, else the numeric solver (`Auto`, default).
    pub method: Method,
    /// Values of the locked joint of a 7-joint arm at which
    /// [`Chain::ik_solutions`] takes every closed-form branch (≥ 1). Default 8.
    pub samples: usize,
    /// The collision check a solution must pass (the arm's own check, built for
    /// the chain being solved): a configuration that meets the tolerances but
    /// collides is not a solution ([`IkOptions::collision_free`]). `None`
    /// (default): no check.
    pub collision: Option<Arc<Checker>>,
}

/// The frame of the task axes that [`IkOptions::mask`] weighs.
///
/// With `R̂` the target rotation, the error `e = [p(q) − p̂, φ]`, `φ = log(R(q) R̂ᵀ)`,
/// is read in the base frame (`Base`) or in the target frame (`Target`):
/// `e_T = [R̂ᵀ(p(q) − p̂), R̂ᵀ φ]`, where `R̂ᵀ φ = log(R̂ᵀ R(q))` is the rotation
/// vector of the tool relative to the target, in target axes. So with `Target`,
/// `mask = [1, 1, 1, 1, 1, 0]` holds the position and the tool's z (approach) axis
/// on the target's and leaves the roll about it free: `R̂ᵀR = Rot_z(γ)` exactly
/// when the z axes agree, and then `R̂ᵀφ = [0, 0, γ]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum MaskFrame {
    /// Axes of the base frame (Robotics Toolbox's `mask`).
    #[default]
    Base,
    /// Axes of the target pose's frame; needs a pose target.
    Target,
}

impl MaskFrame {
    /// `"base"` or `"target"`, the names used in Python.
    pub fn as_str(self) -> &'static str {
        match self {
            MaskFrame::Base => "base",
            MaskFrame::Target => "target",
        }
    }

    /// The frame named `name` (`"base"` or `"target"`).
    ///
    /// # Errors
    /// Any other name.
    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "base" => Ok(MaskFrame::Base),
            "target" => Ok(MaskFrame::Target),
            other => Err(Error::OutOfRange {
                name: "mask_frame",
                message: format!("expected \"base\" or \"target\", got {other:?}"),
            }),
        }
    }
}

/// The position tolerance of an arm of unit length scale, length units.
pub const DEFAULT_TOL: f64 = 1e-9;

/// The default position tolerance per unit of [`Chain::length_scale`] (see
/// [`default_tol`]).
pub const TOL_PER_LENGTH: f64 = 1e-13;

/// The default position tolerance of `chain`, length units:
/// `max(DEFAULT_TOL, TOL_PER_LENGTH · chain.length_scale())`.
///
/// Why relative: coordinates of magnitude `L` are only known to about `ε L`
/// (ε = 2.2e-16), and forward kinematics over `n` joints rounds to about `n ε`
/// times [`Chain::length_scale`]. An absolute `1e-9` is a few ulps of a target a
/// million length units from the origin (a mobile base modelled as a prismatic
/// joint of limits ±999,999 m, as Robotics Toolbox models Frankie) and below one
/// ulp beyond 1e7 units, where no configuration can meet it and the solver
/// exhausts every restart. `1e-13 · scale` is 450 ε times the scale, ten times
/// the rounding of chains up to 45 joints; for every arm up to 10,000 length
/// units across (the paper's arm in millimetres, any arm in metres short of a
/// long rail) the tolerance is `1e-9` exactly as before.
///
/// # Examples
/// ```
/// use arm5dof::{ik::default_tol, Chain};
/// assert_eq!(default_tol(&Chain::paper_arm()), 1e-9); // 218 mm across
/// ```
pub fn default_tol(chain: &Chain) -> f64 {
    DEFAULT_TOL.max(TOL_PER_LENGTH * chain.length_scale())
}

impl Default for IkOptions {
    fn default() -> Self {
        IkOptions {
            tol: DEFAULT_TOL,
            orientation_tol: 1e-9,
            step_tol: 1e-12,
            max_iter: 100,
            restarts: 100,
            seed: 0,
            weights: [1.0, 1.0],
            mask: None,
            unreachable_patience: 0,
            mask_frame: MaskFrame::Base,
            timeout: None,
            method: Method::Auto,
            samples: 8,
            collision: None,
        }
    }
}

impl IkOptions {
    /// The defaults for `chain`: [`IkOptions::default`] with `tol` =
    /// [`default_tol`]`(chain)`.
    pub fn for_chain(chain: &Chain) -> IkOptions {
        IkOptions {
            tol: default_tol(chain),
            ..IkOptions::default()
        }
    }

    /// Checks every field.
    ///
    /// # Errors
    /// A tolerance that is not finite and positive, `max_iter == 0`, weights
    /// that are negative, non-finite or both zero, a mask entry that is negative or
    /// non-finite, an all-zero mask, a mask with weights other than `[1, 1]`, or a
    /// timeout that is NaN or not positive.
    pub fn validate(&self) -> Result<()> {
        for (name, v) in [
            ("tol", self.tol),
            ("orientation_tol", self.orientation_tol),
            ("step_tol", self.step_tol),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::OutOfRange {
                    name,
                    message: format!("expected a finite number > 0, got {v}"),
                });
            }
        }
        if self.max_iter == 0 {
            return Err(Error::OutOfRange {
                name: "max_iter",
                message: "expected an integer >= 1, got 0".into(),
            });
        }
        let [wp, wo] = self.weights;
        if !(wp.is_finite() && wo.is_finite() && wp >= 0.0 && wo >= 0.0 && wp + wo > 0.0) {
            return Err(Error::OutOfRange {
                name: "weights",
                message: format!(
                    "expected (position, orientation) weights, finite, >= 0 and not both 0, got ({wp}, {wo})"
                ),
            });
        }
        for (k, w) in self.weights.iter().enumerate() {
            check_weight("weights", k, *w)?;
        }
        if self.samples == 0 {
            return Err(Error::OutOfRange {
                name: "samples",
                message: "expected an integer >= 1, got 0".into(),
            });
        }
        if let Some(t) = self.timeout {
            if t.is_nan() || t <= 0.0 {
                return Err(Error::OutOfRange {
                    name: "timeout",
                    message: format!("expected a number of seconds > 0 (or None), got {t}"),
                });
            }
        }
        if let Some(mask) = &self.mask {
            if let Some(i) = mask.iter().position(|m| !m.is_finite()) {
                return Err(Error::NonFinite {
                    name: "mask",
                    index: i,
                    value: mask[i],
                });
            }
            if let Some(i) = mask.iter().position(|m| *m < 0.0) {
                return Err(Error::OutOfRange {
                    name: "mask",
                    message: format!(
                        "mask[{i}]: expected a weight >= 0 (0 frees the axis), got {}",
                        mask[i]
                    ),
                });
            }
            for (k, w) in mask.iter().enumerate() {
                check_weight("mask", k, *w)?;
            }
            if mask.iter().all(|m| *m == 0.0) {
                return Err(Error::OutOfRange {
                    name: "mask",
                    message: "expected at least one non-zero weight, got all zeros".into(),
                });
            }
            if self.weights != [1.0, 1.0] {
                return Err(Error::OutOfRange {
                    name: "weights",
                    message: "weights and mask are exclusive (the mask holds per-axis weights: \
                              give (w_p, w_p, w_p, w_o, w_o, w_o))"
                        .into(),
                });
            }
        }
        Ok(())
    }

    /// The instant [`IkOptions::timeout`] ends a solve started now; `None` without
    /// a timeout or when the instant is beyond what the clock represents
    /// (saturated: such a budget never runs out).
    pub(super) fn deadline(&self) -> Option<Instant> {
        let t = Duration::try_from_secs_f64(self.timeout?).ok()?;
        Instant::now().checked_add(t)
    }

    /// Whether `q` (inside the limits) passes [`IkOptions::collision`]: the one
    /// test by which every solver — numeric attempts, closed-form branches —
    /// accepts a configuration that meets the tolerances as a solution.
    pub(crate) fn collision_free(&self, q: &[f64]) -> bool {
        self.collision.as_ref().is_none_or(|c| !c.collides(q))
    }

    /// Whether a mask asks for any rotation axis.
    pub(super) fn masks_rotation(&self) -> bool {
        matches!(&self.mask, Some(m) if m[3..].iter().any(|w| *w != 0.0))
    }
}

/// The range of a non-zero weight: the squares of weighted residuals must neither
/// overflow nor underflow for errors between `1e-50` and `1e50`.
const WEIGHT_RANGE: (f64, f64) = (1e-100, 1e100);

/// A weight is 0 or inside [`WEIGHT_RANGE`] (negative and non-finite weights are
/// reported by the callers' own checks first).
fn check_weight(name: &'static str, k: usize, w: f64) -> Result<()> {
    let (lo, hi) = WEIGHT_RANGE;
    if w.is_finite() && w > 0.0 && !(lo..=hi).contains(&w) {
        return Err(Error::OutOfRange {
            name,
            message: format!(
                "{name}[{k}]: expected 0 or a weight in [{lo:e}, {hi:e}], got {w:e} \
                 (scale the others instead)"
            ),
        });
    }
    Ok(())
}

/// Number of residual rows of `target` under `opts`.
pub(super) fn residual_rows(target: &Target, opts: &IkOptions) -> usize {
    match (target, &opts.mask) {
        (Target::Position(_), _) => 3,
        (Target::Pose(_), None) => MAX_ROWS,
        (Target::Pose(_), Some(_)) => {
            if opts.masks_rotation() {
                6
            } else {
                3
            }
        }
    }
}

/// The change of axes from the base frame to the mask's frame: identity, or `R̂ᵀ`
/// of a pose target (rows = the target's columns).
#[derive(Clone, Copy)]
pub(super) enum Axes<'t> {
    Base,
    Target(&'t Pose),
}

impl Axes<'_> {
    #[inline(always)]
    pub(super) fn apply(&self, v: &[f64; 3]) -> [f64; 3] {
        match self {
            Axes::Base => *v,
            Axes::Target(pt) => [dot(&pt.x, v), dot(&pt.y, v), dot(&pt.z, v)],
        }
    }
}

/// The axes `opts.mask` weighs for `target` ([`IkOptions::mask_frame`]).
#[inline]
pub(super) fn mask_axes<'t>(target: &'t Target, opts: &IkOptions) -> Axes<'t> {
    match (target, opts.mask_frame) {
        (Target::Pose(pt), MaskFrame::Target) => Axes::Target(pt),
        _ => Axes::Base,
    }
}

/// Weights, a mask with rotation axes, or a mask in the target frame need a pose
/// target.
pub(super) fn check_mask(
    t: &Target,
    opts: &IkOptions,
    name: &'static str,
    row: Option<usize>,
) -> Result<()> {
    if matches!(t, Target::Position(_)) && opts.weights != [1.0, 1.0] {
        return Err(Error::OutOfRange {
            name: "weights",
            message: "only used with (4, 4) pose targets; a position target needs none".into(),
        });
    }
    if let (Target::Position(_), Some(mask)) = (t, &opts.mask) {
        let at = match row {
            Some(r) => format!("{name}[{r}]"),
            None => name.to_string(),
        };
        if opts.mask_frame == MaskFrame::Target {
            return Err(Error::OutOfRange {
                name: "mask_frame",
                message: format!(
                    "mask_frame=\"target\" needs a (4, 4) pose target (its axes are the \
                     target's); {at} is a position"
                ),
            });
        }
        if let Some(i) = (3..6).find(|&i| mask[i] != 0.0) {
            return Err(Error::OutOfRange {
                name: "mask",
                message: format!(
                    "the rotation axes mask[3:6] need a (4, 4) pose target; {at} is a position, \
                     so only mask[0:3] may be non-zero, got mask[{i}] = {}",
                    mask[i]
                ),
            });
        }
    }
    Ok(())
}

/// The checks of a single-target call: options, the target, the mask against it.
pub(super) fn check_one(target: &Target, opts: &IkOptions) -> Result<()> {
    opts.validate()?;
    check_target(target, "target", None)?;
    check_mask(target, opts, "target", None)
}

pub(super) fn check_target(t: &Target, name: &'static str, row: Option<usize>) -> Result<()> {
    let vals: &[f64] = match t {
        Target::Position(p) => p,
        Target::Pose(p) => {
            for v in [p.x, p.y, p.z, p.translation].iter().flatten() {
                if !v.is_finite() {
                    return Err(Error::OutOfRange {
                        name,
                        message: format!("expected finite pose entries, got {v}"),
                    });
                }
            }
            return Ok(());
        }
    };
    if let Some(i) = vals.iter().position(|x| !x.is_finite()) {
        return Err(match row {
            Some(r) => Error::NonFiniteBatch {
                name,
                row: r,
                col: i,
                value: vals[i],
            },
            None => Error::NonFinite {
                name,
                index: i,
                value: vals[i],
            },
        });
    }
    Ok(())
}
