//! The DH chain model: joint kinds, constant offsets, joint limits, convention.
//!
//! A [`Chain`] is immutable once built and holds no scratch state, so one chain can
//! be shared by any number of threads (`Chain: Send + Sync`).

use crate::error::{Error, Result};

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

/// Per-joint constants of the hot loop, computed once when the chain is built.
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
}

/// A serial chain of revolute and prismatic joints with joint limits.
#[derive(Debug, Clone, PartialEq)]
pub struct Chain {
    rows: Vec<DhRow>,
    lower: Vec<f64>,
    upper: Vec<f64>,
    convention: Convention,
    pub(crate) consts: Vec<JointConst>,
}

impl Chain {
    /// Builds a chain, validating every row and limit.
    ///
    /// `lower`/`upper` have one entry per joint (radians for revolute joints, the
    /// arm's length unit for prismatic ones); `±inf` means unbounded.
    ///
    /// # Errors
    /// No rows, a non-finite DH parameter, limits of the wrong length, a NaN limit
    /// or `lower > upper`.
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
        let n = rows.len();
        for (name, v) in [("lower", &lower), ("upper", &upper)] {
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
            if lower[j] > upper[j] {
                return Err(Error::LimitOrder {
                    joint: j,
                    lower: lower[j],
                    upper: upper[j],
                });
            }
        }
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
                }
            })
            .collect();
        Ok(Chain {
            rows,
            lower,
            upper,
            convention,
            consts,
        })
    }

    /// The 5-DOF medical arm of the paper: Table 1 with the limits of eq. (1),
    /// `0 <= q <= [60°, 200 mm, 60°, 45°, 30°]`, in millimetres and radians.
    pub fn paper_arm() -> Self {
        let deg = std::f64::consts::PI / 180.0;
        let r =
            |kind, theta: f64, d, a, alpha: f64| DhRow::new(kind, theta * deg, d, a, alpha * deg);
        use JointKind::{Prismatic as P, Revolute as R};
        let rows = vec![
            r(R, 0.0, 0.0, 0.0, 90.0),
            r(P, 90.0, 0.0, 0.0, 0.0),
            r(R, 0.0, 0.0, 0.0, -90.0),
            r(R, 0.0, 0.0, 10.0, -90.0),
            r(R, 0.0, 0.0, 8.0, -90.0),
        ];
        let upper = vec![60.0 * deg, 200.0, 60.0 * deg, 45.0 * deg, 30.0 * deg];
        Chain::new(rows, vec![0.0; 5], upper, Convention::Standard)
            .expect("the paper's table is valid")
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.rows.len()
    }

    /// The DH rows.
    pub fn rows(&self) -> &[DhRow] {
        &self.rows
    }

    /// Lower joint limits.
    pub fn lower(&self) -> &[f64] {
        &self.lower
    }

    /// Upper joint limits.
    pub fn upper(&self) -> &[f64] {
        &self.upper
    }

    /// The DH convention.
    pub fn convention(&self) -> Convention {
        self.convention
    }

    /// The joint kinds as a string of `R` and `P`, e.g. `"RPRRR"`.
    pub fn kinds(&self) -> String {
        self.rows.iter().map(|r| r.kind.letter()).collect()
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
