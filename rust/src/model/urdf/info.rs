//! What an arm carries beside its kinematics: the names and shapes of its links,
//! per-joint velocity and effort limits, named configurations and the link pairs
//! whose collisions are not checked. Read from URDF and SRDF, given by TOML arms,
//! written back by the URDF writer; no kinematic computation reads it.

use super::links::LinkShape;

/// The arm's description beyond the chain (see the module docs). Empty vectors
/// mean "not known": `link_names` then defaults to `base`, `link1` ... `linkn`, and
/// the limits to NaN.
#[derive(Debug, Clone, Default)]
pub struct ArmInfo {
    /// One per chain frame: the base link, then the child link of each joint.
    pub link_names: Vec<String>,
    pub visuals: Vec<LinkShape>,
    pub collisions: Vec<LinkShape>,
    /// Per joint, the largest speed (rad/s or length unit/s); NaN where not given.
    pub velocity: Vec<f64>,
    /// Per joint, the largest effort (N·m or N); NaN where not given.
    pub effort: Vec<f64>,
    /// Named configurations (SRDF `group_state`), in the order read.
    pub named: Vec<(String, Vec<f64>)>,
    /// `(link, link, reason)` pairs never checked for collision (SRDF).
    pub disabled_pairs: Vec<(String, String, String)>,
    /// The chain's joints that follow another (URDF `<mimic>`), in chain order;
    /// their couplings are the chain's ([`crate::Chain::coupling`]).
    pub mimic: Vec<MimicJoint>,
}

/// A joint of the chain that follows another (`<mimic>`): its index among the
/// chain's evaluated joints ([`Chain::joint_count`]), its name, the independent
/// joint it follows (an index into `q`) and how.
#[derive(Debug, Clone, PartialEq)]
pub struct MimicJoint {
    pub index: usize,
    pub name: String,
    pub source: usize,
    pub multiplier: f64,
    pub offset: f64,
}

/// Equal element by element, NaN equal to NaN (a limit that is not given).
fn same(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(x, y)| x == y || (x.is_nan() && y.is_nan()))
}

impl PartialEq for ArmInfo {
    fn eq(&self, o: &Self) -> bool {
        self.link_names == o.link_names
            && self.visuals == o.visuals
            && self.collisions == o.collisions
            && same(&self.velocity, &o.velocity)
            && same(&self.effort, &o.effort)
            && self.named == o.named
            && self.disabled_pairs == o.disabled_pairs
            && self.mimic == o.mimic
    }
}
