//! The crate's one error type.
//!
//! Every fault a caller can cause is a variant with the fields that say what went
//! wrong; the Python binding maps each onto the package's exception hierarchy in one
//! place (`py/mod.rs`). Nothing a user can influence panics.

/// Errors raised by the kinematics core.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// An arm was described with no joints.
    #[error("rows: an arm needs at least one joint, got none")]
    NoJoints,
    /// A DH row's kind is neither `R` nor `P`.
    #[error("rows[{row}].kind: expected 'R' (revolute) or 'P' (prismatic), got {got:?}")]
    BadKind { row: usize, got: String },
    /// A DH row holds a NaN or an infinity.
    #[error("rows[{row}].{field}: expected a finite number, got {value}")]
    NonFiniteRow {
        row: usize,
        field: &'static str,
        value: f64,
    },
    /// A joint-limit vector does not have one entry per joint.
    #[error("{name}: expected {expected} values (one per joint), got {got}")]
    LimitLength {
        name: &'static str,
        expected: usize,
        got: usize,
    },
    /// A joint limit is NaN.
    #[error("{name}[{joint}]: expected a number or +-inf, got NaN")]
    NanLimit { name: &'static str, joint: usize },
    /// Both limits of a joint are the same infinity (no value lies between them).
    #[error("joint {joint}: limits [{lower}, {upper}] hold no value; expected lower < +inf and upper > -inf")]
    EmptyLimits {
        joint: usize,
        lower: f64,
        upper: f64,
    },
    /// A constant transform (joint origin, base, tool) is not a finite rigid motion.
    #[error("{at}: {message}")]
    BadTransform { at: String, message: String },
    /// An arm description (URDF, joint list) that cannot be built; `at` names the
    /// source and element.
    #[error("{at}: {message}")]
    ArmDefinition { at: String, message: String },
    /// A lower joint limit exceeds its upper limit.
    #[error("joint {joint}: lower limit {lower} > upper limit {upper}")]
    LimitOrder {
        joint: usize,
        lower: f64,
        upper: f64,
    },
    /// A joint vector (or batch) has the wrong length.
    #[error("{name}: expected {expected} values per configuration, got {got}")]
    ConfigLength {
        name: &'static str,
        expected: usize,
        got: usize,
    },
    /// A joint value or target is NaN or infinite.
    #[error("{name}[{index}]: expected a finite number, got {value}")]
    NonFinite {
        name: &'static str,
        index: usize,
        value: f64,
    },
    /// A value in a batch of configurations or targets is NaN or infinite.
    #[error("{name}[{row}, {col}]: expected a finite number, got {value}")]
    NonFiniteBatch {
        name: &'static str,
        row: usize,
        col: usize,
        value: f64,
    },
    /// An IK pose target is not a homogeneous rigid transform; `at` names it
    /// (`target` or `targets[k]`).
    #[error("{at}: {message}")]
    BadTarget { at: String, message: String },
    /// An argument is outside its allowed range.
    #[error("{name}: {message}")]
    OutOfRange { name: &'static str, message: String },
    /// An output would need more memory than the caller's budget allows; raised
    /// before anything large is allocated.
    #[error("{what} needs {needed} bytes ({needed_gib:.2} GiB) but the memory budget is {limit} bytes ({limit_gib:.2} GiB); {advice}", needed_gib = *needed as f64 / 1073741824.0, limit_gib = *limit as f64 / 1073741824.0)]
    MemoryLimit {
        what: String,
        needed: u64,
        limit: u64,
        advice: &'static str,
    },
    /// An allocation of a size the caller chose failed (or overflowed `usize`).
    #[error("{what}: {bytes:.4e} bytes could not be allocated")]
    OutOfMemory { what: String, bytes: f64 },
}

/// Result alias of the crate.
pub type Result<T> = std::result::Result<T, Error>;

/// [`Error::MemoryLimit`] when `needed` bytes for `what` exceed `limit`.
///
/// # Errors
/// `needed > limit`.
pub fn check_memory(
    what: impl FnOnce() -> String,
    needed: u64,
    limit: u64,
    advice: &'static str,
) -> Result<()> {
    if needed <= limit {
        return Ok(());
    }
    Err(Error::MemoryLimit {
        what: what(),
        needed,
        limit,
        advice,
    })
}
