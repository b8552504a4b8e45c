//! The chain model: joints, constant transforms, joint limits, base and tool.
//!
//! A joint is a constant rigid transform followed by a motion about (revolute) or
//! along (prismatic) a unit axis; a chain is `base · joint_1 ⋯ joint_n · tip · tool`.
//! A DH table (standard or modified) and a general list of joints (what a URDF
//! file describes: origins, axes, fixed joints folded into the origins) are two
//! ways to build the same model; DH chains keep a structured fast path
//! ([`crate::fk`]).
//!
//! A [`Chain`] is immutable once built and holds no scratch state, so one chain can
//! be shared by any number of threads (`Chain: Send + Sync`).

use crate::error::{Error, Result};
use crate::math::{norm, Pose};

/// What a joint's variable moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum JointKind {
    /// Revolute: the joint variable (radians) adds to θ.
    Revolute,
    /// Prismatic: the joint variable (length units) adds to d.
    Prismatic,
}

impl JointKind {
    /// The one-letter code, `'R'` or `'P'`.
    pub fn letter(self) -> char {
        match self {
            JointKind::Revolute => 'R',
            JointKind::Prismatic => 'P',
        }
    }

    /// Parses `"R"`/`"P"` (either case); `row` names the row in the error.
    pub fn parse(s: &str, row: usize) -> Result<Self> {
        match s.trim() {
            "R" | "r" => Ok(JointKind::Revolute),
            "P" | "p" => Ok(JointKind::Prismatic),
            other => Err(Error::BadKind {
                row,
                got: other.to_string(),
            }),
        }
    }
}

/// Table 1 of the paper, as printed: `(kind, θ [deg], d [mm], a [mm], α [deg])`.
/// The one copy of the table: [`Chain::paper_arm`] and the Python package's
/// `arm5dof.PAPER_DH_ROWS` are built from it.
pub const PAPER_DH_ROWS: [(JointKind, f64, f64, f64, f64); 5] = [
    (JointKind::Revolute, 0.0, 0.0, 0.0, 90.0),
    (JointKind::Prismatic, 90.0, 0.0, 0.0, 0.0),
    (JointKind::Revolute, 0.0, 0.0, 0.0, -90.0),
    (JointKind::Revolute, 0.0, 0.0, 10.0, -90.0),
    (JointKind::Revolute, 0.0, 0.0, 8.0, -90.0),
];

/// Eq. (1) of the paper: the upper joint limits, degrees (revolute) and
/// millimetres (prismatic); every lower limit is 0.
pub const PAPER_QMAX: [f64; 5] = [60.0, 200.0, 60.0, 45.0, 30.0];

/// Which product of elementary transforms one DH row stands for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Convention {
    /// Standard (distal) DH: `A_i = Rz(θ) Tz(d) Tx(a) Rx(α)`, the paper's formula.
    Standard,
    /// Modified (proximal, Craig) DH: `A_i = Rx(α) Tx(a) Rz(θ) Tz(d)`.
    Modified,
}

/// One row of a DH table: the joint kind and the constant parameters.
///
/// `theta` and `d` are the constant offsets; the joint variable adds to `theta`
/// (revolute) or to `d` (prismatic). Angles in radians.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DhRow {
    pub kind: JointKind,
    pub theta: f64,
    pub d: f64,
    pub a: f64,
    pub alpha: f64,
}

impl DhRow {
    /// A row `(kind, theta, d, a, alpha)`, angles in radians.
    ///
    /// # Examples
    /// ```
    /// use arm5dof::{DhRow, JointKind};
    /// let row = DhRow::new(JointKind::Prismatic, std::f64::consts::FRAC_PI_2, 0.0, 0.0, 0.0);
    /// assert_eq!(row.kind, JointKind::Prismatic);
    /// ```
    pub const fn new(kind: JointKind, theta: f64, d: f64, a: f64, alpha: f64) -> Self {
        DhRow {
            kind,
            theta,
            d,
            a,
            alpha,
        }
    }
}

/// One joint of a general chain: the constant transform `origin` from the previous
/// joint's frame (or the base) to this joint's frame, then a motion of the joint
/// variable about (revolute, radians) or along (prismatic, length units) `axis`,
/// given in this joint's frame. A URDF `<joint>` is exactly this.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Joint {
    pub kind: JointKind,
    pub origin: Pose,
    /// Any non-zero direction; the chain uses it normalised and keeps it as given.
    pub axis: [f64; 3],
}

/// How one joint's value follows the arm's configuration `q`:
/// `multiplier · q[source] + offset` (a URDF `<mimic>`); an independent joint is
/// `q[source]` itself (multiplier 1, offset 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coupling {
    /// The index into `q` (the independent joints) this joint follows.
    pub source: usize,
    pub multiplier: f64,
    pub offset: f64,
}

impl Coupling {
    /// The independent joint `source` itself.
    pub const fn independent(source: usize) -> Self {
        Coupling {
            source,
            multiplier: 1.0,
            offset: 0.0,
        }
    }
}

/// How the chain's joints are described; chosen when it is built.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Model {
    DhStandard,
    DhModified,
    General,
}

/// Per-joint constants of the hot loop, computed once when the chain is built.
///
/// Every joint is evaluated as `(constant part) · Rz(θ) · Tz(d)` with
/// `(sin θ, cos θ, d)` from [`Chain::joint_trig`]: DH rows directly, general joints
/// after a constant change of basis that puts their axis on z (see [`Chain::general`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct JointConst {
    pub kind: JointKind,
    pub theta: f64,
    pub d: f64,
    pub a: f64,
    pub ca: f64,
    pub sa: f64,
    /// `(sin θ, cos θ)` of the offset, used for prismatic joints (θ is constant).
    pub st: f64,
    pub ct: f64,
    /// General joints: the constant `K` of `F_i = F_{i-1} · K · Rz(θ) Tz(d)` in the
    /// evaluation basis (the identity, unused, for DH rows).
    pub k: Pose,
}

/// A general joint's evaluation frame `F_i` and the frame reported to users,
/// `F_i · corr` (`None`: the identity).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct GeneralLink {
    pub corr: Option<Pose>,
}

/// A serial chain of revolute and prismatic joints with joint limits, a base
/// transform (world ← chain base) and a tool transform (flange → tool point).
///
/// A general chain may have coupled (mimic) joints ([`Chain::coupled`]): its
/// configuration `q` then holds the independent joints only ([`Chain::dof`] of
/// them, with their kinds and limits), and the kernels run on the full joint
/// vector ([`Chain::joint_count`] values) that [`Chain::with_joint_values`] makes
/// from `q` in one place; the Jacobian's columns of the full vector are summed
/// into `q`'s with the multipliers, also in one place
/// ([`Chain::jacobian_from_frames`]). A chain without couplings takes neither step.
#[derive(Debug, Clone, PartialEq)]
pub struct Chain {
    rows: Vec<DhRow>,
    joints: Vec<Joint>,
    tip: Pose,
    lower: Vec<f64>,
    upper: Vec<f64>,
    convention: Convention,
    base: Pose,
    tool: Pose,
    /// The kinds of the independent joints (`q`'s entries).
    kinds: Vec<JointKind>,
    /// Per joint of the full vector, how it follows `q`; `None`: every joint is
    /// independent (the full vector is `q`).
    coupling: Option<Vec<Coupling>>,
    pub(crate) model: Model,
    /// Per joint of the full vector (see [`Chain::joint_count`]).
    pub(crate) consts: Vec<JointConst>,
    pub(crate) links: Vec<GeneralLink>,
    /// The evaluation frame `F_n` to the tool: the tool (DH) or
    /// `corr_n · tip · tool` (general); `None` when it is the identity.
    pub(crate) post: Option<Pose>,
    /// The base transform, `None` when it is the identity.
    pub(crate) pre: Option<Pose>,
    /// Per joint: the axis and a point on it in reported frame [`Chain::jac_frame`].
    jac_axis: Vec<[f64; 3]>,
    jac_point: Vec<[f64; 3]>,
}

/// Largest deviation of `RᵀR` from the identity accepted for a rotation.
const RIGID_TOL: f64 = 1e-9;

/// Checks that `p` is a finite rigid transform; `at` names it in the error.
pub fn check_rigid(p: &Pose, at: &str) -> Result<()> {
    let bad = |message: String| Error::BadTransform {
        at: at.to_string(),
        message,
    };
    let cols = [p.x, p.y, p.z, p.translation];
    if cols.iter().flatten().any(|v| !v.is_finite()) {
        return Err(bad("expected a finite 4x4 rigid transform".into()));
    }
    let r = p.rotation();
    let dev = (r.transpose() * r - nalgebra::Matrix3::identity()).amax();
    if dev > RIGID_TOL || r.determinant() < 0.0 {
        return Err(bad(format!(
            "the rotation part is not a rotation matrix (|RᵀR − I| = {dev:.3e}, det = {:.6})",
            r.determinant()
        )));
    }
    Ok(())
}

fn check_limits(n: usize, lower: &[f64], upper: &[f64]) -> Result<()> {
    for (name, v) in [("lower", lower), ("upper", upper)] {
        if v.len() != n {
            return Err(Error::LimitLength {
                name,
                expected: n,
                got: v.len(),
            });
        }
        if let Some(joint) = v.iter().position(|x| x.is_nan()) {
            return Err(Error::NanLimit { name, joint });
        }
    }
    for j in 0..n {
        let (lo, hi) = (lower[j], upper[j]);
        if lo > hi {
            return Err(Error::LimitOrder {
                joint: j,
                lower: lo,
                upper: hi,
            });
        }
        if lo == f64::INFINITY || hi == f64::NEG_INFINITY {
            return Err(Error::EmptyLimits {
                joint: j,
                lower: lo,
                upper: hi,
            });
        }
    }
    Ok(())
}

/// Checks the couplings of [`Chain::coupled`]: one per joint, sources in range,
/// every independent joint followed, finite multipliers and offsets.
fn check_coupling(coupling: &[Coupling], joints: usize, kinds: &[JointKind]) -> Result<()> {
    let bad = |message: String| Error::ArmDefinition {
        at: "coupling".into(),
        message,
    };
    if coupling.len() != joints {
        return Err(bad(format!(
            "expected one coupling per joint ({joints}), got {}",
            coupling.len()
        )));
    }
    for (k, c) in coupling.iter().enumerate() {
        if c.source >= kinds.len() {
            return Err(bad(format!(
                "joint {k} follows independent joint {}, but there are {}",
                c.source,
                kinds.len()
            )));
        }
        if !(c.multiplier.is_finite() && c.offset.is_finite()) {
            return Err(bad(format!(
                "joint {k}: expected a finite multiplier and offset, got {} and {}",
                c.multiplier, c.offset
            )));
        }
    }
    if let Some(i) = (0..kinds.len()).find(|&i| coupling.iter().all(|c| c.source != i)) {
        return Err(bad(format!("no joint follows independent joint {i}")));
    }
    Ok(())
}

/// A rotation `S` (as a pose without translation) with `S e_z = u` for a unit `u`:
/// a signed permutation (exact) when `u` is a coordinate axis.
fn basis_for(u: [f64; 3]) -> Pose {
    let e = |i: usize| {
        let mut v = [0.0; 3];
        v[i] = 1.0;
        v
    };
    let neg = |v: [f64; 3]| [-v[0], -v[1], -v[2]];
    let cols = match u {
        [0.0, 0.0, 1.0] => return Pose::IDENTITY,
        [0.0, 0.0, -1.0] => [e(0), neg(e(1)), neg(e(2))],
        [1.0, 0.0, 0.0] => [e(1), e(2), e(0)],
        [-1.0, 0.0, 0.0] => [e(2), e(1), neg(e(0))],
        [0.0, 1.0, 0.0] => [e(2), e(0), e(1)],
        [0.0, -1.0, 0.0] => [e(0), e(2), neg(e(1))],
        _ => {
            let a = if u[0].abs() < 0.9 { e(0) } else { e(1) };
            let k = crate::math::dot(&a, &u);
            let x = [a[0] - k * u[0], a[1] - k * u[1], a[2] - k * u[2]];
            let nx = norm(&x);
            let x = [x[0] / nx, x[1] / nx, x[2] / nx];
            [x, crate::math::cross(&u, &x), u]
        }
    };
    Pose {
        x: cols[0],
        y: cols[1],
        z: cols[2],
        translation: [0.0; 3],
    }
}

fn non_identity(p: Pose) -> Option<Pose> {
    (p != Pose::IDENTITY).then_some(p)
}

impl Chain {
    /// Builds a chain from a DH table, validating every row and limit.
    ///
    /// `lower`/`upper` have one entry per joint (radians for revolute joints, the
    /// arm's length unit for prismatic ones); `±inf` means unbounded.
    ///
    /// # Errors
    /// No rows, a non-finite DH parameter, limits of the wrong length, a NaN limit,
    /// `lower > upper`, or `lower = +inf` / `upper = -inf`.
    ///
    /// # Examples
    /// ```
    /// use arm5dof::{Chain, Convention, DhRow, JointKind};
    /// let row = DhRow { kind: JointKind::Revolute, theta: 0.0, d: 0.0, a: 1.0, alpha: 0.0 };
    /// let arm = Chain::new(vec![row; 2], vec![-3.0; 2], vec![3.0; 2], Convention::Standard).unwrap();
    /// assert_eq!(arm.dof(), 2);
    /// ```
    pub fn new(
        rows: Vec<DhRow>,
        lower: Vec<f64>,
        upper: Vec<f64>,
        convention: Convention,
    ) -> Result<Self> {
        if rows.is_empty() {
            return Err(Error::NoJoints);
        }
        for (i, r) in rows.iter().enumerate() {
            for (field, value) in [
                ("theta", r.theta),
                ("d", r.d),
                ("a", r.a),
                ("alpha", r.alpha),
            ] {
                if !value.is_finite() {
                    return Err(Error::NonFiniteRow {
                        row: i,
                        field,
                        value,
                    });
                }
            }
        }
        check_limits(rows.len(), &lower, &upper)?;
        let consts = rows
            .iter()
            .map(|r| {
                let (sa, ca) = r.alpha.sin_cos();
                let (st, ct) = r.theta.sin_cos();
                JointConst {
                    kind: r.kind,
                    theta: r.theta,
                    d: r.d,
                    a: r.a,
                    ca: snap(ca),
                    sa: snap(sa),
                    st: snap(st),
                    ct: snap(ct),
                    k: Pose::IDENTITY,
                }
            })
            .collect();
        let model = match convention {
            Convention::Standard => Model::DhStandard,
            Convention::Modified => Model::DhModified,
        };
        Ok(Chain {
            kinds: rows.iter().map(|r| r.kind).collect(),
            coupling: None,
            rows,
            joints: Vec::new(),
            tip: Pose::IDENTITY,
            lower,
            upper,
            convention,
            base: Pose::IDENTITY,
            tool: Pose::IDENTITY,
            model,
            consts,
            links: Vec::new(),
            post: None,
            pre: None,
            jac_axis: Vec::new(),
            jac_point: Vec::new(),
        }
        .finished())
    }

    /// Builds a general chain: `joints` in order from the base, then the constant
    /// transform `tip` from the last joint's frame to the flange (the fixed links
    /// after the last joint; the identity when there are none).
    ///
    /// # Errors
    /// No joints, an origin or `tip` that is not a finite rigid transform, an axis
    /// that is zero or not finite, and the limit errors of [`Chain::new`].
    ///
    /// # Examples
    /// ```
    /// use arm5dof::{Chain, Joint, JointKind, Pose};
    /// let j = |x: f64| Joint { kind: JointKind::Revolute,
    ///     origin: Pose::from_xyz_rpy([x, 0.0, 0.0], [0.0; 3]), axis: [0.0, 0.0, 1.0] };
    /// let tip = Pose::from_xyz_rpy([1.0, 0.0, 0.0], [0.0; 3]);
    /// let arm = Chain::general(vec![j(0.0), j(1.0)], tip, vec![-3.0; 2], vec![3.0; 2]).unwrap();
    /// assert_eq!(arm.fk(&[0.0, 0.0]).unwrap().translation, [2.0, 0.0, 0.0]);
    /// ```
    pub fn general(
        joints: Vec<Joint>,
        tip: Pose,
        lower: Vec<f64>,
        upper: Vec<f64>,
    ) -> Result<Self> {
        let kinds = joints.iter().map(|j| j.kind).collect();
        Self::build_general(joints, tip, kinds, None, lower, upper)
    }

    /// A general chain with coupled (mimic) joints: `joints` as for
    /// [`Chain::general`], and per joint its [`Coupling`] to the configuration
    /// `q`, whose independent joints have the kinds `kinds` and the limits
    /// `lower`/`upper`. Couplings that make every joint independent, in order,
    /// build exactly the chain of [`Chain::general`].
    ///
    /// # Errors
    /// As [`Chain::general`]; a coupling list of the wrong length, a source out of
    /// range, an independent joint no joint follows, a non-finite multiplier or
    /// offset.
    ///
    /// # Examples
    /// ```
    /// use arm5dof::{Chain, Coupling, Joint, JointKind, Pose};
    /// let j = |x: f64| Joint { kind: JointKind::Revolute,
    ///     origin: Pose::from_xyz_rpy([x, 0.0, 0.0], [0.0; 3]), axis: [0.0, 0.0, 1.0] };
    /// // the second joint turns twice as far as the first
    /// let follow = Coupling { source: 0, multiplier: 2.0, offset: 0.0 };
    /// let arm = Chain::coupled(vec![j(0.0), j(1.0)], Pose::IDENTITY,
    ///     vec![Coupling::independent(0), follow], vec![JointKind::Revolute],
    ///     vec![-1.0], vec![1.0]).unwrap();
    /// assert_eq!((arm.dof(), arm.joint_count()), (1, 2));
    /// ```
    pub fn coupled(
        joints: Vec<Joint>,
        tip: Pose,
        coupling: Vec<Coupling>,
        kinds: Vec<JointKind>,
        lower: Vec<f64>,
        upper: Vec<f64>,
    ) -> Result<Self> {
        check_coupling(&coupling, joints.len(), &kinds)?;
        let trivial = coupling.len() == kinds.len()
            && (coupling.iter().enumerate()).all(|(k, c)| *c == Coupling::independent(k));
        Self::build_general(
            joints,
            tip,
            kinds,
            (!trivial).then_some(coupling),
            lower,
            upper,
        )
    }

    fn build_general(
        joints: Vec<Joint>,
        tip: Pose,
        kinds: Vec<JointKind>,
        coupling: Option<Vec<Coupling>>,
        lower: Vec<f64>,
        upper: Vec<f64>,
    ) -> Result<Self> {
        if joints.is_empty() {
            return Err(Error::NoJoints);
        }
        let mut bases = Vec::with_capacity(joints.len());
        for (i, j) in joints.iter().enumerate() {
            check_rigid(&j.origin, &format!("joints[{i}].origin"))?;
            let len = norm(&j.axis);
            if !(len.is_finite() && len > 0.0) {
                return Err(Error::BadTransform {
                    at: format!("joints[{i}].axis"),
                    message: format!("expected a finite non-zero direction, got {:?}", j.axis),
                });
            }
            bases.push(basis_for([
                j.axis[0] / len,
                j.axis[1] / len,
                j.axis[2] / len,
            ]));
        }
        check_rigid(&tip, "tip")?;
        check_limits(kinds.len(), &lower, &upper)?;
        let mut links = Vec::with_capacity(joints.len());
        let mut consts = Vec::with_capacity(joints.len());
        let mut prev_inv = Pose::IDENTITY;
        for (j, s) in joints.iter().zip(&bases) {
            consts.push(JointConst {
                kind: j.kind,
                theta: 0.0,
                d: 0.0,
                a: 0.0,
                ca: 1.0,
                sa: 0.0,
                st: 0.0,
                ct: 1.0,
                k: prev_inv.compose(&j.origin).compose(s),
            });
            links.push(GeneralLink {
                corr: non_identity(s.inverse()),
            });
            prev_inv = s.inverse();
        }
        Ok(Chain {
            rows: Vec::new(),
            kinds,
            coupling,
            joints,
            tip,
            lower,
            upper,
            convention: Convention::Standard,
            base: Pose::IDENTITY,
            tool: Pose::IDENTITY,
            model: Model::General,
            consts,
            links,
            post: None,
            pre: None,
            jac_axis: Vec::new(),
            jac_point: Vec::new(),
        }
        .finished())
    }

    /// The same chain mounted at `base` (world ← chain base).
    ///
    /// # Errors
    /// `base` is not a finite rigid transform.
    pub fn with_base(&self, base: Pose) -> Result<Self> {
        check_rigid(&base, "base")?;
        let mut c = self.clone();
        c.base = base;
        Ok(c.finished())
    }

    /// The same chain with the tool `tool` (flange → tool point).
    ///
    /// # Errors
    /// `tool` is not a finite rigid transform.
    pub fn with_tool(&self, tool: Pose) -> Result<Self> {
        check_rigid(&tool, "tool")?;
        let mut c = self.clone();
        c.tool = tool;
        Ok(c.finished())
    }

    /// Derives `post` and the Jacobian tables from the description.
    fn finished(mut self) -> Self {
        let end = match self.model {
            Model::General => {
                let corr = self
                    .links
                    .last()
                    .and_then(|l| l.corr)
                    .unwrap_or(Pose::IDENTITY);
                corr.compose(&self.tip).compose(&self.tool)
            }
            _ => self.tool,
        };
        self.post = non_identity(end);
        self.pre = non_identity(self.base);
        // The axis of joint i is z of evaluation frame F_f (f = jac_frame(i)); the
        // reported frame is F_f · corr_f, or F_n · post for f = n.
        let n = self.joint_count();
        let inv_end = end.inverse();
        self.jac_axis.clear();
        self.jac_point.clear();
        for i in 0..n {
            let f = self.jac_frame(i);
            let (axis, point) = if f == n {
                (inv_end.rotate(&[0.0, 0.0, 1.0]), inv_end.translation)
            } else if self.model == Model::General {
                (self.joint_axis_unit(i), [0.0; 3])
            } else {
                ([0.0, 0.0, 1.0], [0.0; 3])
            };
            self.jac_axis.push(axis);
            self.jac_point.push(point);
        }
        self
    }

    /// Per joint, the axis and a point on it in reported frame [`Chain::jac_frame`].
    pub(crate) fn jac_axis(&self) -> &[[f64; 3]] {
        &self.jac_axis
    }

    pub(crate) fn jac_point(&self) -> &[[f64; 3]] {
        &self.jac_point
    }

    fn joint_axis_unit(&self, i: usize) -> [f64; 3] {
        let a = self.joints[i].axis;
        let len = norm(&a);
        [a[0] / len, a[1] / len, a[2] / len]
    }

    /// The frame (index into `0..=n`) whose z axis and origin carry joint `i`'s axis:
    /// `i` for standard DH (the axis is `z_{i-1}`), `i + 1` otherwise.
    #[inline(always)]
    pub(crate) fn jac_frame(&self, i: usize) -> usize {
        match self.model {
            Model::DhStandard => i,
            _ => i + 1,
        }
    }

    /// The 5-DOF medical arm of the paper: [`PAPER_DH_ROWS`] with the limits of
    /// eq. (1), `0 <= q <= PAPER_QMAX`, in millimetres and radians.
    pub fn paper_arm() -> Self {
        let deg = std::f64::consts::PI / 180.0;
        let rows = PAPER_DH_ROWS
            .iter()
            .map(|&(kind, theta, d, a, alpha)| DhRow::new(kind, theta * deg, d, a, alpha * deg))
            .collect();
        let upper = PAPER_DH_ROWS
            .iter()
            .zip(PAPER_QMAX)
            .map(|(row, q)| match row.0 {
                JointKind::Revolute => q * deg,
                JointKind::Prismatic => q,
            })
            .collect();
        Chain::new(rows, vec![0.0; 5], upper, Convention::Standard)
            .expect("the paper's table is valid")
    }

    /// Number of independent joints: the length of a configuration `q`.
    pub fn dof(&self) -> usize {
        self.kinds.len()
    }

    /// Number of joints the kernels evaluate: [`Chain::dof`] plus the coupled
    /// (mimic) ones. The chain has `joint_count() + 1` frames.
    #[inline(always)]
    pub fn joint_count(&self) -> usize {
        self.consts.len()
    }

    /// Whether some joint is coupled to another (a mimic joint).
    #[inline(always)]
    pub fn has_coupling(&self) -> bool {
        self.coupling.is_some()
    }

    /// Per joint of the full vector, how it follows `q` (`None` without couplings).
    pub fn coupling(&self) -> Option<&[Coupling]> {
        self.coupling.as_deref()
    }

    /// Calls `f` with the full joint vector of the configuration `q` (see
    /// [`Chain::coupled`]): `q` itself without couplings, else the values
    /// `multiplier · q[source] + offset`, on the stack for up to 32 joints.
    #[inline(always)]
    pub fn with_joint_values<T>(&self, q: &[f64], f: impl FnOnce(&[f64]) -> T) -> T {
        match &self.coupling {
            None => f(q),
            Some(c) => {
                let mut stack = [0.0; 32];
                let mut heap = Vec::new();
                let full: &mut [f64] = if c.len() <= stack.len() {
                    &mut stack[..c.len()]
                } else {
                    heap.resize(c.len(), 0.0);
                    &mut heap
                };
                expand_into(c, q, full);
                f(full)
            }
        }
    }

    /// [`Chain::with_joint_values`] of a row-major batch of configurations.
    pub(crate) fn with_batch_values<T>(&self, qs: &[f64], f: impl FnOnce(&[f64]) -> T) -> T {
        match &self.coupling {
            None => f(qs),
            Some(c) => {
                let (n, m) = (self.dof(), c.len());
                let rows = qs.len() / n;
                let mut full = vec![0.0; rows * m];
                for (q, o) in qs.chunks_exact(n).zip(full.chunks_exact_mut(m)) {
                    expand_into(c, q, o);
                }
                f(&full)
            }
        }
    }

    /// The limits of joint `k` of the full vector: its independent joint's, mapped
    /// through the coupling.
    fn full_limits(&self, k: usize) -> (f64, f64) {
        match &self.coupling {
            None => (self.lower[k], self.upper[k]),
            Some(c) => {
                let Coupling {
                    source,
                    multiplier: w,
                    offset,
                } = c[k];
                let (a, b) = (self.lower[source], self.upper[source]);
                // 0 · inf is NaN: a joint that does not move stays at its offset
                let map = |x: f64| if w == 0.0 { offset } else { w * x + offset };
                let (a, b) = (map(a), map(b));
                (a.min(b), a.max(b))
            }
        }
    }

    /// The first joint of the full vector that moves with independent joint `i`.
    fn first_follower(&self, i: usize) -> usize {
        match &self.coupling {
            None => i,
            Some(c) => c.iter().position(|c| c.source == i).unwrap_or(c.len()),
        }
    }

    /// The DH rows of a chain built from a DH table (`None` for a general chain).
    pub fn dh_rows(&self) -> Option<&[DhRow]> {
        (self.model != Model::General).then_some(&self.rows[..])
    }

    /// The joints of a general chain (`None` for a DH chain).
    pub fn joints(&self) -> Option<&[Joint]> {
        (self.model == Model::General).then_some(&self.joints[..])
    }

    /// The constant transform after the last joint (general chains; the identity
    /// for DH chains).
    pub fn tip(&self) -> Pose {
        self.tip
    }

    /// The base transform (world ← chain base).
    pub fn base(&self) -> Pose {
        self.base
    }

    /// The tool transform (flange → tool point).
    pub fn tool(&self) -> Pose {
        self.tool
    }

    /// The kind of every joint.
    pub fn joint_kinds(&self) -> &[JointKind] {
        &self.kinds
    }

    /// Lower joint limits.
    pub fn lower(&self) -> &[f64] {
        &self.lower
    }

    /// Upper joint limits.
    pub fn upper(&self) -> &[f64] {
        &self.upper
    }

    /// The DH convention (meaningful for DH chains; `Standard` for general ones).
    pub fn convention(&self) -> Convention {
        self.convention
    }

    /// The joint kinds as a string of `R` and `P`, e.g. `"RPRRR"`.
    pub fn kinds(&self) -> String {
        self.kinds.iter().map(|k| k.letter()).collect()
    }

    /// The middle of the joint limits (the paper's first IK guess, `q_max / 2`).
    ///
    /// A joint bounded on one side only takes that bound; an unbounded joint takes 0.
    pub fn mid(&self) -> Vec<f64> {
        self.lower
            .iter()
            .zip(&self.upper)
            .map(|(&lo, &hi)| match (lo.is_finite(), hi.is_finite()) {
                (true, true) => 0.5 * (lo + hi),
                (true, false) => lo,
                (false, true) => hi,
                (false, false) => 0.0,
            })
            .collect()
    }

    /// Checks that `q` has one value per joint and that every value is finite.
    pub fn check_config(&self, q: &[f64], name: &'static str) -> Result<()> {
        if q.len() != self.dof() {
            return Err(Error::ConfigLength {
                name,
                expected: self.dof(),
                got: q.len(),
            });
        }
        if let Some(index) = q.iter().position(|x| !x.is_finite()) {
            return Err(Error::NonFinite {
                name,
                index,
                value: q[index],
            });
        }
        Ok(())
    }

    /// Whether every joint value lies in `[lower - tol, upper + tol]`.
    pub fn within_limits(&self, q: &[f64], tol: f64) -> bool {
        q.len() == self.dof()
            && q.iter()
                .zip(self.lower.iter().zip(&self.upper))
                .all(|(x, (lo, hi))| *lo - tol <= *x && *x <= *hi + tol)
    }

    /// The largest length of the translation joint `i`'s transform adds over its
    /// limits (infinite for a prismatic joint with an infinite limit): for a DH row
    /// `√(a² + d_max²)`, `d_max = max |d + q|`; for a general joint `|t + q·u|` at
    /// the worse limit (a convex function of `q`).
    ///
    /// `i` indexes the full joint vector ([`Chain::joint_count`]).
    pub fn link_reach(&self, i: usize) -> f64 {
        let (lo, hi) = self.full_limits(i);
        let prismatic = self.consts[i].kind == JointKind::Prismatic;
        match self.model {
            Model::General => {
                let k = &self.consts[i].k;
                let at = |q: f64| {
                    norm(&[
                        k.translation[0] + q * k.z[0],
                        k.translation[1] + q * k.z[1],
                        k.translation[2] + q * k.z[2],
                    ])
                };
                if prismatic {
                    at(lo).max(at(hi))
                } else {
                    norm(&k.translation)
                }
            }
            _ => {
                let r = &self.rows[i];
                let d = if prismatic {
                    (r.d + lo).abs().max((r.d + hi).abs())
                } else {
                    r.d.abs()
                };
                r.a.hypot(d)
            }
        }
    }

    /// The length of the constant translations of joint `i` (`|a| + |d|` for a DH
    /// row, `|t|` for a general joint), without the joint's own motion; `i`
    /// indexes the full joint vector.
    pub fn link_length(&self, i: usize) -> f64 {
        match self.model {
            Model::General => norm(&self.consts[i].k.translation),
            _ => self.rows[i].a.abs() + self.rows[i].d.abs(),
        }
    }

    /// The distance from the last joint's frame to the tool point.
    pub fn tool_length(&self) -> f64 {
        self.post.map_or(0.0, |p| norm(&p.translation))
    }
}

impl Chain {
    /// The finite range a grid enumerates and random sampling draws joint `i`
    /// from: its limits when finite; for a revolute joint with an infinite limit
    /// one turn from its finite limit, or `[−π, π]` (continuous joint; the upper
    /// end is the same angle as the lower one). `None` for a prismatic joint with
    /// an infinite limit.
    pub fn joint_range(&self, i: usize) -> Option<(f64, f64)> {
        let (lo, hi) = (self.lower[i], self.upper[i]);
        let turn = 2.0 * std::f64::consts::PI;
        match (lo.is_finite(), hi.is_finite(), self.kinds[i]) {
            (true, true, _) => Some((lo, hi)),
            (_, _, JointKind::Prismatic) => None,
            (true, false, _) => Some((lo, lo + turn)),
            (false, true, _) => Some((hi - turn, hi)),
            (false, false, _) => Some((-0.5 * turn, 0.5 * turn)),
        }
    }

    /// Whether joint `i` is revolute with an infinite limit, so that
    /// [`Chain::joint_range`] spans exactly one turn.
    pub fn is_full_turn(&self, i: usize) -> bool {
        self.kinds[i] == JointKind::Revolute
            && !(self.lower[i].is_finite() && self.upper[i].is_finite())
    }

    /// A length scale for prismatic joints without finite limits: the sum of the
    /// constant link lengths ([`Chain::link_length`]) plus the finite prismatic
    /// ranges and the tool's offset, at least 1. The IK restart box is widened by
    /// the target's distance from the base.
    pub fn sample_length(&self) -> f64 {
        let mut s = self.tool_length();
        for i in 0..self.joint_count() {
            s += self.link_length(i);
            if self.consts[i].kind == JointKind::Prismatic {
                let (lo, hi) = self.full_limits(i);
                let span = hi - lo;
                if span.is_finite() {
                    s += span;
                }
            }
        }
        s.max(1.0)
    }

    /// A bound on the distance from joint `i`'s axis (or any point on it) to the
    /// tool point, anywhere in the joint box: the translations of joints `i ..
    /// n` ([`Chain::link_reach`]) plus the tool's offset, since the axis passes
    /// within the translation of joint `i` of the frame before it (standard DH:
    /// through its origin; modified DH and general joints: after their constant
    /// offset). `reach_from(0)` is [`Chain::reach_bound`] without the base offset.
    ///
    /// # Examples
    /// ```
    /// use arm5dof::Chain;
    /// // the paper's arm: the links of 10 and 8 mm after the rail
    /// assert_eq!(Chain::paper_arm().reach_from(2), 18.0);
    /// ```
    ///
    /// With coupled joints the sum starts at the first joint that moves with `q[i]`.
    pub fn reach_from(&self, i: usize) -> f64 {
        let first = self.first_follower(i);
        (first..self.joint_count())
            .map(|k| self.link_reach(k))
            .sum::<f64>()
            + self.tool_length()
    }

    /// An upper bound of the tool point's distance from the world origin over the
    /// whole box of joint values: `|t_base| + Σ_i` [`Chain::link_reach`]` + |t_tool|`
    /// (each rigid transform moves a point by at most the length of its
    /// translation). Infinite for a prismatic joint with an infinite limit. A
    /// position target farther than this is provably unreachable.
    ///
    /// # Examples
    /// ```
    /// use arm5dof::Chain;
    /// // the paper's arm: 200 mm of rail plus links of 10 and 8 mm
    /// assert_eq!(Chain::paper_arm().reach_bound(), 218.0);
    /// ```
    pub fn reach_bound(&self) -> f64 {
        let links: f64 = (0..self.joint_count()).map(|i| self.link_reach(i)).sum();
        norm(&self.base.translation) + links + self.tool_length()
    }

    /// The arm's length scale, length units: [`Chain::reach_bound`] (the largest
    /// distance from the world origin that forward kinematics can produce, so
    /// that its rounding is about `n ε` times this), or where that is infinite (a
    /// prismatic joint with an infinite limit) the base offset plus
    /// [`Chain::sample_length`]. The IK's default position tolerance is relative
    /// to it ([`crate::ik::default_tol`]).
    ///
    /// # Examples
    /// ```
    /// use arm5dof::Chain;
    /// assert_eq!(Chain::paper_arm().length_scale(), 218.0);
    /// ```
    pub fn length_scale(&self) -> f64 {
        let r = self.reach_bound();
        if r.is_finite() {
            r
        } else {
            norm(&self.base.translation) + self.sample_length()
        }
    }

    /// A normalising span per joint for joint-step comparisons: the limit range
    /// when finite, otherwise 2π (revolute) or [`Chain::sample_length`] (prismatic).
    pub fn joint_spans(&self) -> Vec<f64> {
        let len = self.sample_length();
        (0..self.dof())
            .map(|i| {
                let span = self.upper[i] - self.lower[i];
                if span.is_finite() && span > 0.0 {
                    span
                } else if span == 0.0 {
                    1.0
                } else {
                    match self.kinds[i] {
                        JointKind::Revolute => 2.0 * std::f64::consts::PI,
                        JointKind::Prismatic => len,
                    }
                }
            })
            .collect()
    }
}

/// The full joint vector `full` of the configuration `q` through `coupling`.
#[inline(always)]
fn expand_into(coupling: &[Coupling], q: &[f64], full: &mut [f64]) {
    for (v, c) in full.iter_mut().zip(coupling) {
        *v = c.multiplier * q[c.source] + c.offset;
    }
}

/// Rounds values within 1e-16 of 0 or ±1 to them exactly, so that the cosine of
/// a 90° twist is an exact zero (as in the paper's tables) instead of 6e-17.
fn snap(x: f64) -> f64 {
    const EPS: f64 = 1e-15;
    if x.abs() < EPS {
        0.0
    } else if (x - 1.0).abs() < EPS {
        1.0
    } else if (x + 1.0).abs() < EPS {
        -1.0
    } else {
        x
    }
}
