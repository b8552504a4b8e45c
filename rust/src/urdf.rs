//! Serial chains from URDF robot descriptions.
//!
//! The XML is read by the `urdf-rs` crate; this module picks the chain and maps it
//! onto the chain model ([`Chain::general`]) as the URDF specification
//! (<http://wiki.ros.org/urdf/XML/joint>) defines it: a joint's `<origin xyz rpy>`
//! is the transform from the parent link's frame to the joint (= child link)
//! frame, `<axis>` is in the joint frame (default `(1, 0, 0)`, normalised), a
//! `revolute` or `prismatic` joint takes its `<limit lower upper>`, a `continuous`
//! joint has none (`±inf`), and `fixed` joints fold into the constant transforms
//! between the movable ones.

use crate::dh::{Chain, Joint, JointKind};
use crate::error::{Error, Result};
use crate::geometry::Pose;
use std::collections::{BTreeMap, BTreeSet};

/// A chain read from URDF with the names it came with.
#[derive(Debug, Clone, PartialEq)]
pub struct UrdfChain {
    pub chain: Chain,
    /// The movable joints' names, base to tip.
    pub joint_names: Vec<String>,
    /// The `<robot name>`.
    pub robot_name: String,
    pub base_link: String,
    pub tip_link: String,
}

fn bad(message: String) -> Error {
    Error::ArmDefinition {
        at: "urdf".into(),
        message,
    }
}

fn list(names: &BTreeSet<&str>) -> String {
    let v: Vec<String> = names.iter().map(|n| format!("{n:?}")).collect();
    format!("[{}]", v.join(", "))
}

/// Reads the chain from `base_link` (default: the root link) to `tip_link`
/// (default: the only leaf below the base) of the URDF text `xml`.
///
/// # Errors
/// Not URDF (xacro macros, malformed XML or numbers), a joint naming an unknown
/// link, no single root, several leaves and no `tip_link` (the message lists
/// them), an unknown link, a tip not below the base, a `mimic`, `planar`,
/// `floating` or `spherical` joint on the chain, a revolute or prismatic joint
/// without `<limit>`, a zero axis, or no movable joint between base and tip.
///
/// # Examples
/// ```
/// let xml = r#"<robot name="r"><link name="a"/><link name="b"/>
///   <joint name="j" type="continuous"><parent link="a"/><child link="b"/>
///   <origin xyz="0 0 1"/><axis xyz="0 0 1"/></joint></robot>"#;
/// let u = arm5dof::urdf::chain_from_urdf(xml, None, None).unwrap();
/// assert_eq!(u.joint_names, ["j"]);
/// assert_eq!(u.chain.upper(), [f64::INFINITY]);
/// assert_eq!(u.chain.fk(&[0.5]).unwrap().translation, [0.0, 0.0, 1.0]);
/// ```
pub fn chain_from_urdf(
    xml: &str,
    base_link: Option<&str>,
    tip_link: Option<&str>,
) -> Result<UrdfChain> {
    // An expanded file may keep the xmlns:xacro declaration; macros mean it is not.
    if xml.contains("<xacro:") {
        return Err(bad(
            "this is a xacro file, not URDF: expand it first (`xacro robot.urdf.xacro > robot.urdf`)"
                .into(),
        ));
    }
    let robot = urdf_rs::read_from_string(xml).map_err(|e| bad(format!("cannot read: {e}")))?;
    let links: BTreeSet<&str> = robot.links.iter().map(|l| l.name.as_str()).collect();
    // The joint whose child each link is, and the links below each link.
    let mut parent_joint: BTreeMap<&str, usize> = BTreeMap::new();
    let mut children: BTreeMap<&str, Vec<&str>> = BTreeMap::new();
    for (k, j) in robot.joints.iter().enumerate() {
        for (role, link) in [("parent", &j.parent.link), ("child", &j.child.link)] {
            if !links.contains(link.as_str()) {
                return Err(bad(format!(
                    "joint {:?}: {role} link {link:?} is not a <link> of the robot",
                    j.name
                )));
            }
        }
        if parent_joint.insert(&j.child.link, k).is_some() {
            return Err(bad(format!(
                "link {:?} is the child of more than one joint",
                j.child.link
            )));
        }
        children
            .entry(&j.parent.link)
            .or_default()
            .push(&j.child.link);
    }
    let check_link = |name: &str, arg: &str| -> Result<()> {
        if links.contains(name) {
            Ok(())
        } else {
            Err(bad(format!(
                "{arg}: no link named {name:?}; the links are {}",
                list(&links)
            )))
        }
    };
    let base = match base_link {
        Some(b) => {
            check_link(b, "base_link")?;
            b
        }
        None => {
            let roots: BTreeSet<&str> = links
                .iter()
                .copied()
                .filter(|l| !parent_joint.contains_key(l))
                .collect();
            match roots.len() {
                1 => roots.first().copied().unwrap_or_default(),
                0 => return Err(bad("no root link (the joints form a loop)".into())),
                _ => {
                    return Err(bad(format!(
                        "several root links {}; choose one with base_link=",
                        list(&roots)
                    )))
                }
            }
        }
    };
    let tip = match tip_link {
        Some(t) => {
            check_link(t, "tip_link")?;
            t
        }
        None => {
            let mut leaves = BTreeSet::new();
            let mut stack = vec![base];
            while let Some(l) = stack.pop() {
                match children.get(l) {
                    Some(c) => stack.extend(c.iter().copied()),
                    None => {
                        leaves.insert(l);
                    }
                }
            }
            if leaves.len() != 1 {
                return Err(bad(format!(
                    "the tree below {base:?} has {} leaf links {}; choose the tip with tip_link=",
                    leaves.len(),
                    list(&leaves)
                )));
            }
            leaves.first().copied().unwrap_or_default()
        }
    };
    // Walk up from the tip to the base.
    let mut path = Vec::new();
    let mut at = tip;
    while at != base {
        match parent_joint.get(at) {
            Some(&k) => {
                path.push(k);
                at = &robot.joints[k].parent.link;
            }
            None => {
                return Err(bad(format!(
                    "tip link {tip:?} is not below base link {base:?}"
                )))
            }
        }
    }
    path.reverse();
    let mut joints = Vec::new();
    let (mut lower, mut upper, mut names) = (Vec::new(), Vec::new(), Vec::new());
    let mut acc = Pose::IDENTITY;
    for k in path {
        let j = &robot.joints[k];
        let origin = acc.compose(&Pose::from_xyz_rpy(j.origin.xyz.0, j.origin.rpy.0));
        use urdf_rs::JointType as T;
        let (kind, lo, hi) = match j.joint_type {
            T::Fixed => {
                acc = origin;
                continue;
            }
            T::Continuous => (JointKind::Revolute, f64::NEG_INFINITY, f64::INFINITY),
            T::Revolute | T::Prismatic => {
                if j.limit == urdf_rs::JointLimit::default() {
                    return Err(bad(format!(
                        "joint {:?} is {} but has no <limit lower upper>",
                        j.name,
                        format!("{:?}", j.joint_type).to_lowercase()
                    )));
                }
                let kind = if j.joint_type == T::Revolute {
                    JointKind::Revolute
                } else {
                    JointKind::Prismatic
                };
                (kind, j.limit.lower, j.limit.upper)
            }
            ref other => {
                return Err(bad(format!(
                    "joint {:?} is {}; a serial chain takes revolute, continuous, \
                     prismatic and fixed joints only",
                    j.name,
                    format!("{other:?}").to_lowercase()
                )))
            }
        };
        if let Some(m) = &j.mimic {
            return Err(bad(format!(
                "joint {:?} mimics joint {:?}; mimic joints on the chain are not supported \
                 (choose a tip_link before it)",
                j.name, m.joint
            )));
        }
        let axis = j.axis.xyz.0;
        let len = axis[0].hypot(axis[1]).hypot(axis[2]);
        if !(len.is_finite() && len > 0.0) {
            return Err(bad(format!(
                "joint {:?}: expected a finite non-zero <axis xyz>, got {axis:?}",
                j.name
            )));
        }
        joints.push(Joint {
            kind,
            origin,
            axis: [axis[0] / len, axis[1] / len, axis[2] / len],
        });
        lower.push(lo);
        upper.push(hi);
        names.push(j.name.clone());
        acc = Pose::IDENTITY;
    }
    if joints.is_empty() {
        return Err(bad(format!(
            "no movable joint between base link {base:?} and tip link {tip:?}"
        )));
    }
    let chain = Chain::general(joints, acc, lower, upper).map_err(|e| match e {
        Error::LimitOrder {
            joint,
            lower,
            upper,
        }
        | Error::EmptyLimits {
            joint,
            lower,
            upper,
        } => bad(format!(
            "joint {:?}: limits [{lower}, {upper}] hold no value (expected lower <= upper)",
            names[joint]
        )),
        other => other,
    })?;
    Ok(UrdfChain {
        chain,
        joint_names: names,
        robot_name: robot.name.clone(),
        base_link: base.to_string(),
        tip_link: tip.to_string(),
    })
}
