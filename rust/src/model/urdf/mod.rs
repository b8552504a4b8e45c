//! Serial chains from URDF robot descriptions.
//!
//! The document is read by [`read`] (links and joints only); this module checks
//! that they form a tree, picks the chain and maps it onto the chain model
//! ([`Chain::general`]) as the URDF specification
//! (<http://wiki.ros.org/urdf/XML/joint>) defines it: a joint's `<origin xyz rpy>`
//! is the transform from the parent link's frame to the joint (= child link)
//! frame, `<axis>` is in the joint frame (default `(1, 0, 0)`, normalised), a
//! `revolute` or `prismatic` joint takes its `<limit lower upper>`, a `continuous`
//! joint has none (`±inf`), and `fixed` joints fold into the constant transforms
//! between the movable ones.
//!
//! A URDF describes a tree (<http://wiki.ros.org/urdf/XML/model>): link and joint
//! names are unique, every link is the child of at most one joint, and following
//! parents never comes back to a link. Documents that break this are refused with
//! the names involved, before any walk over the tree.

pub mod info;
pub mod links;
mod read;
pub mod resolve;
pub mod shapes;
mod srdf;
pub mod write;

use crate::error::{Error, Result};
use crate::math::Pose;
use crate::model::{Chain, Coupling, Joint, JointKind};
use info::{ArmInfo, MimicJoint};
use read::{line_at, JointSpec, JointType, Robot};
use std::collections::{BTreeMap, BTreeSet};
use std::path::PathBuf;

/// A chain read from URDF with the names it came with.
#[derive(Debug, Clone, PartialEq)]
pub struct UrdfChain {
    pub chain: Chain,
    /// The independent joints' names (`q`), base to tip.
    pub joint_names: Vec<String>,
    /// The `<robot name>`.
    pub robot_name: String,
    pub base_link: String,
    pub tip_link: String,
    /// Link names and shapes, velocity and effort limits.
    pub info: ArmInfo,
}

/// How to read a URDF: which chain, and where its mesh files are.
#[derive(Debug, Clone, Default)]
pub struct UrdfOptions<'a> {
    /// The link the chain starts at (default: the root link).
    pub base_link: Option<&'a str>,
    /// The link it ends at (default: the only leaf below the base).
    pub tip_link: Option<&'a str>,
    /// The folder of the file (relative mesh paths and packages are found from it).
    pub folder: Option<PathBuf>,
    /// Folders holding ROS packages, for `package://` URIs (as Pinocchio's
    /// `package_dirs`).
    pub package_dirs: Vec<PathBuf>,
    /// The text of an SRDF for the robot: its `group_state`s become named
    /// configurations, its `disable_collisions` the disabled pairs.
    pub srdf: Option<&'a str>,
    /// A planning group of the SRDF that chooses the chain (instead of
    /// `base_link`/`tip_link`).
    pub group: Option<&'a str>,
}

fn bad(message: String) -> Error {
    Error::ArmDefinition {
        at: "urdf".into(),
        message,
    }
}

fn list<'a>(names: impl IntoIterator<Item = &'a str>) -> String {
    let v: Vec<String> = names.into_iter().map(|n| format!("{n:?}")).collect();
    format!("[{}]", v.join(", "))
}

/// Reads the chain from `base_link` (default: the root link) to `tip_link`
/// (default: the only leaf below the base) of the URDF text `xml`.
///
/// # Errors
/// Not URDF (xacro macros, malformed XML or numbers), duplicate link or joint
/// names, a joint naming an unknown link, a link that is the child of two joints,
/// joints that form a loop (the message lists it), no single root, several leaves
/// and no `tip_link` (the message lists them), an unknown link, a tip not below
/// the base, a `mimic`, `planar` or `floating` joint on the chain, a revolute or
/// prismatic joint without `<limit>`, a zero axis, or no movable joint between
/// base and tip.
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
    read_urdf(
        xml,
        &UrdfOptions {
            base_link,
            tip_link,
            ..UrdfOptions::default()
        },
    )
}

/// Reads the chain of the URDF text `xml` chosen by `options`, with its links'
/// shapes (mesh URIs resolved through `options`) and joint limits.
///
/// # Errors
/// As [`chain_from_urdf`].
pub fn read_urdf(xml: &str, options: &UrdfOptions<'_>) -> Result<UrdfChain> {
    let robot = read::read_robot(xml)?;
    let tree = Tree::new(&robot, xml)?;
    let srdf = options.srdf.map(srdf::read_srdf).transpose()?;
    let (base_link, tip_link) = match (&srdf, options.group) {
        (_, None) => (options.base_link.map(str::to_string), options.tip_link.map(str::to_string)),
        (None, Some(_)) => return Err(bad("group: a planning group needs an SRDF (srdf=)".into())),
        (Some(_), Some(_)) if options.base_link.is_some() || options.tip_link.is_some() => {
            return Err(bad(
                "group: the SRDF group chooses the chain; give group= or base_link=/tip_link=, not both"
                    .into(),
            ))
        }
        (Some(s), Some(g)) => {
            let (b, t) = s.group_chain(g, &|j| tree.joint_links(j))?;
            (Some(b), Some(t))
        }
    };
    let base = match base_link.as_deref() {
        Some(b) => tree.check_link(b, "base_link")?,
        None => tree.root()?,
    };
    let tip = match tip_link.as_deref() {
        Some(t) => tree.check_link(t, "tip_link")?,
        None => tree.only_leaf(base)?,
    };
    let path = tree.path(base, tip)?;
    let built = build_chain(&robot, &path, base, tip, xml)?;
    let movable = &built.independent;
    let joint_names: Vec<String> = movable.iter().map(|j| j.name.clone()).collect();
    let resolve =
        |uri: &str| resolve::resolve_uri(uri, options.folder.as_deref(), &options.package_dirs);
    let links = links::place_links(&tree, &path, base, &resolve);
    let mut info = ArmInfo {
        link_names: links.names,
        visuals: links.visuals,
        collisions: links.collisions,
        velocity: movable.iter().map(|j| j.velocity).collect(),
        effort: movable.iter().map(|j| j.effort).collect(),
        mimic: built.mimic,
        ..ArmInfo::default()
    };
    if let Some(s) = srdf {
        info.named = named_states(&s, &joint_names);
        info.disabled_pairs = s.disabled;
    }
    Ok(UrdfChain {
        chain: built.chain,
        joint_names,
        robot_name: robot.name.clone(),
        base_link: base.to_string(),
        tip_link: tip.to_string(),
        info,
    })
}

/// The SRDF states that set at least one of the chain's joints, as joint vectors
/// ordered as `joint_names`; a joint a state does not set is 0 (Pinocchio's
/// neutral configuration, as its `loadReferenceConfigurations` fills them).
fn named_states(s: &srdf::Srdf, joint_names: &[String]) -> Vec<(String, Vec<f64>)> {
    s.states
        .iter()
        .filter_map(|st| {
            let value = |n: &String| st.values.iter().find(|(j, _)| j == n).map(|v| v.1);
            joint_names.iter().any(|n| value(n).is_some()).then(|| {
                let q = joint_names
                    .iter()
                    .map(|n| value(n).unwrap_or(0.0))
                    .collect();
                (st.name.clone(), q)
            })
        })
        .collect()
}

/// The links of a robot and the joints between them, checked to be a tree.
struct Tree<'r> {
    robot: &'r Robot,
    links: BTreeSet<&'r str>,
    /// The joint (index into `robot.joints`) whose child each link is.
    parent_joint: BTreeMap<&'r str, usize>,
    /// The links right below each link.
    children: BTreeMap<&'r str, Vec<&'r str>>,
}

impl<'r> Tree<'r> {
    /// # Errors
    /// Duplicate names, unknown links, a link with two parents, a loop.
    fn new(robot: &'r Robot, xml: &str) -> Result<Self> {
        let mut first_at: BTreeMap<&str, usize> = BTreeMap::new();
        for l in &robot.links {
            if let Some(first) = first_at.insert(&l.name, l.pos) {
                return Err(bad(format!(
                    "two links are named {:?} (lines {} and {}): link names must be unique",
                    l.name,
                    line_at(xml, first),
                    line_at(xml, l.pos)
                )));
            }
        }
        let links: BTreeSet<&str> = first_at.keys().copied().collect();
        let mut joint_at: BTreeMap<&str, usize> = BTreeMap::new();
        let mut parent_joint: BTreeMap<&str, usize> = BTreeMap::new();
        let mut children: BTreeMap<&str, Vec<&str>> = BTreeMap::new();
        for (k, j) in robot.joints.iter().enumerate() {
            if let Some(first) = joint_at.insert(&j.name, j.pos) {
                return Err(bad(format!(
                    "two joints are named {:?} (lines {} and {}): joint names must be unique",
                    j.name,
                    line_at(xml, first),
                    line_at(xml, j.pos)
                )));
            }
            for (role, link) in [("parent", &j.parent), ("child", &j.child)] {
                if !links.contains(link.as_str()) {
                    return Err(bad(format!(
                        "joint {:?}: {role} link {link:?} is not a <link> of the robot",
                        j.name
                    )));
                }
            }
            if let Some(other) = parent_joint.insert(&j.child, k) {
                return Err(bad(format!(
                    "link {:?} is the child of more than one joint ({:?} and {:?}); \
                     in a URDF tree each link has one parent joint",
                    j.child, robot.joints[other].name, j.name
                )));
            }
            children.entry(&j.parent).or_default().push(&j.child);
        }
        let tree = Tree {
            robot,
            links,
            parent_joint,
            children,
        };
        tree.check_no_loop()?;
        Ok(tree)
    }

    /// `(parent, child, depth of the child)` of the joint named `name`.
    fn joint_links(&self, name: &str) -> Option<(String, String, usize)> {
        let j = self.robot.joints.iter().find(|j| j.name == name)?;
        let mut depth = 0;
        let mut at = j.child.as_str();
        // the tree has no loop (checked): at most one step per link
        while let Some(p) = self.parent(at) {
            depth += 1;
            at = p;
            if depth > self.links.len() {
                break;
            }
        }
        Some((j.parent.clone(), j.child.clone(), depth))
    }

    /// The parent link of `link` (`None` at a root).
    fn parent(&self, link: &str) -> Option<&'r str> {
        self.parent_joint
            .get(link)
            .map(|&k| self.robot.joints[k].parent.as_str())
    }

    /// Refuses a cycle of parent links: each link has at most one parent, so
    /// following parents from every link, marking the links of the current walk,
    /// finds every cycle in time linear in the number of links.
    fn check_no_loop(&self) -> Result<()> {
        // 1: on the current walk, 2: known to lead to a root
        let mut state: BTreeMap<&str, u8> = BTreeMap::new();
        for &start in &self.links {
            let mut walk = Vec::new();
            let mut at = Some(start);
            while let Some(link) = at {
                match state.get(link) {
                    Some(2) => break,
                    Some(_) => {
                        let from = walk.iter().position(|l| *l == link).unwrap_or(0);
                        return Err(self.loop_error(&walk[from..]));
                    }
                    None => {
                        state.insert(link, 1);
                        walk.push(link);
                        at = self.parent(link);
                    }
                }
            }
            for l in walk {
                state.insert(l, 2);
            }
        }
        Ok(())
    }

    /// The error for the cycle `cycle` (each link's parent is the next one).
    fn loop_error(&self, cycle: &[&str]) -> Error {
        let mut links: Vec<&str> = cycle.iter().rev().copied().collect();
        let joints: Vec<&str> = links
            .iter()
            .filter_map(|l| self.parent_joint.get(l))
            .map(|&k| self.robot.joints[k].name.as_str())
            .collect();
        // parent → child order, closed
        links.rotate_right(1);
        links.push(links[0]);
        bad(format!(
            "the joints {} form a loop {}; a URDF describes a tree (remove one of these joints)",
            list(joints.iter().copied()),
            links
                .iter()
                .map(|l| format!("{l:?}"))
                .collect::<Vec<_>>()
                .join(" -> ")
        ))
    }

    fn check_link(&self, name: &'r str, arg: &str) -> Result<&'r str> {
        if self.links.contains(name) {
            Ok(name)
        } else {
            Err(bad(format!(
                "{arg}: no link named {name:?}; the links are {}",
                list(self.links.iter().copied())
            )))
        }
    }

    /// The only link that is no joint's child.
    fn root(&self) -> Result<&'r str> {
        let roots: Vec<&str> = self
            .links
            .iter()
            .copied()
            .filter(|l| !self.parent_joint.contains_key(l))
            .collect();
        match roots[..] {
            [r] => Ok(r),
            // without a loop (checked) no root means no link
            [] => Err(bad("the robot has no <link>".into())),
            _ => Err(bad(format!(
                "several root links {}; choose one with base_link=",
                list(roots.iter().copied())
            ))),
        }
    }

    /// The only leaf of the subtree below `base`.
    fn only_leaf(&self, base: &'r str) -> Result<&'r str> {
        let mut leaves = BTreeSet::new();
        let mut seen = BTreeSet::new();
        let mut stack = vec![base];
        while let Some(l) = stack.pop() {
            if !seen.insert(l) {
                continue;
            }
            match self.children.get(l) {
                Some(c) => stack.extend(c.iter().copied()),
                None => {
                    leaves.insert(l);
                }
            }
        }
        match leaves.len() {
            1 => Ok(leaves.first().copied().unwrap_or(base)),
            k => Err(bad(format!(
                "the tree below {base:?} has {k} leaf links {}; choose the tip with tip_link=",
                list(leaves.iter().copied())
            ))),
        }
    }

    /// The joints from `base` down to `tip`, in that order.
    fn path(&self, base: &str, tip: &'r str) -> Result<Vec<&'r JointSpec>> {
        let mut path = Vec::new();
        let mut at = tip;
        // at most one step per joint: the tree has no loop
        while at != base && path.len() <= self.robot.joints.len() {
            match self.parent_joint.get(at) {
                Some(&k) => {
                    path.push(&self.robot.joints[k]);
                    at = &self.robot.joints[k].parent;
                }
                None => break,
            }
        }
        if at != base {
            return Err(bad(format!(
                "tip link {tip:?} is not below base link {base:?}"
            )));
        }
        path.reverse();
        Ok(path)
    }
}

/// A chain read from the joints of a path, with the names it came with.
struct Built<'r> {
    chain: Chain,
    /// The independent joints (`q`), base to tip: on the chain, or the joint a
    /// mimic joint on the chain follows (a finger's twin beyond the chain).
    independent: Vec<&'r JointSpec>,
    mimic: Vec<MimicJoint>,
}

/// The joint `j`'s value follows: `(source, multiplier, offset)` with `j =
/// multiplier · source + offset`, through mimics of mimics; `j` itself when it
/// mimics nothing.
fn mimic_source<'r>(
    robot: &'r Robot,
    j: &'r JointSpec,
    xml: &str,
) -> Result<(&'r JointSpec, f64, f64)> {
    let (mut at, mut w, mut off) = (j, 1.0, 0.0);
    let mut seen = vec![j.name.as_str()];
    while let Some(m) = &at.mimic {
        let Some(src) = robot.joints.iter().find(|s| s.name == m.joint) else {
            return Err(bad(format!(
                "joint {:?} (line {}) mimics joint {:?}, which the file does not have",
                at.name,
                line_at(xml, at.pos),
                m.joint
            )));
        };
        if seen.contains(&src.name.as_str()) {
            return Err(bad(format!(
                "the <mimic> elements of joints {} follow each other in a loop",
                list(seen.iter().copied())
            )));
        }
        if src.kind == JointType::Fixed {
            return Err(bad(format!(
                "joint {:?} (line {}) mimics joint {:?}, which is fixed (a mimic follows a \
                 movable joint)",
                at.name,
                line_at(xml, at.pos),
                src.name
            )));
        }
        seen.push(&src.name);
        // j = w · at + off and at = m · src + o give j = (w m) · src + (w o + off)
        off += w * m.offset;
        w *= m.multiplier;
        at = src;
    }
    Ok((at, w, off))
}

/// The kind and limits of the movable joint `j` (`None`: fixed).
fn joint_motion(j: &JointSpec, xml: &str) -> Result<Option<(JointKind, f64, f64)>> {
    Ok(Some(match &j.kind {
        JointType::Fixed => return Ok(None),
        JointType::Continuous => (JointKind::Revolute, f64::NEG_INFINITY, f64::INFINITY),
        JointType::Revolute | JointType::Prismatic => {
            let Some([lo, hi]) = j.limit else {
                return Err(bad(format!(
                    "joint {:?} (line {}) is {} but has no <limit lower=\"...\" upper=\"...\"/> \
                         (a joint without limits is \"continuous\")",
                    j.name,
                    line_at(xml, j.pos),
                    j.kind.as_str()
                )));
            };
            let kind = if j.kind == JointType::Revolute {
                JointKind::Revolute
            } else {
                JointKind::Prismatic
            };
            // lower > upper marks a joint without limits in files written for
            // Bullet (its URDF importer reads them so); urdfdom loads them too
            if lo > hi {
                (kind, f64::NEG_INFINITY, f64::INFINITY)
            } else {
                (kind, lo, hi)
            }
        }
        JointType::Other(other) => {
            return Err(bad(format!(
                "joint {:?} is {other}; a serial chain takes revolute, continuous, \
                     prismatic and fixed joints only",
                j.name
            )))
        }
    }))
}

/// The chain of the joints `path` (base to tip) of `robot`, its independent
/// joints and its mimic joints.
fn build_chain<'r>(
    robot: &'r Robot,
    path: &[&'r JointSpec],
    base: &str,
    tip: &str,
    xml: &str,
) -> Result<Built<'r>> {
    let mut joints = Vec::new();
    let (mut lower, mut upper, mut kinds) = (Vec::new(), Vec::new(), Vec::new());
    let (mut independent, mut coupling, mut mimic) = (Vec::new(), Vec::new(), Vec::new());
    let mut acc = Pose::IDENTITY;
    for j in path {
        let origin = acc.compose(&j.origin);
        let Some((kind, _, _)) = joint_motion(j, xml)? else {
            acc = origin;
            continue;
        };
        let (src, multiplier, offset) = mimic_source(robot, j, xml)?;
        let source = match independent
            .iter()
            .position(|s: &&JointSpec| s.name == src.name)
        {
            Some(k) => k,
            None => {
                let Some((k, lo, hi)) = joint_motion(src, xml)? else {
                    unreachable!("mimic_source returns movable joints")
                };
                independent.push(src);
                kinds.push(k);
                lower.push(lo);
                upper.push(hi);
                independent.len() - 1
            }
        };
        if j.mimic.is_some() {
            mimic.push(MimicJoint {
                index: joints.len(),
                name: j.name.clone(),
                source,
                multiplier,
                offset,
            });
        }
        coupling.push(Coupling {
            source,
            multiplier,
            offset,
        });
        let axis = j.axis;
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
        acc = Pose::IDENTITY;
    }
    if joints.is_empty() {
        return Err(bad(format!(
            "no movable joint between base link {base:?} and tip link {tip:?}"
        )));
    }
    let names: Vec<&str> = independent.iter().map(|j| j.name.as_str()).collect();
    let chain =
        Chain::coupled(joints, acc, coupling, kinds, lower, upper).map_err(|e| match e {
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
    Ok(Built {
        chain,
        independent,
        mimic,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn urdf(links: &[&str], joints: &[(&str, &str, &str)]) -> String {
        let mut s = String::from(r#"<robot name="r">"#);
        for l in links {
            s += &format!(r#"<link name="{l}"/>"#);
        }
        for (name, parent, child) in joints {
            s += &format!(
                r#"<joint name="{name}" type="continuous"><parent link="{parent}"/><child link="{child}"/></joint>"#
            );
        }
        s + "</robot>"
    }

    fn err(xml: &str, base: Option<&str>, tip: Option<&str>) -> String {
        chain_from_urdf(xml, base, tip).unwrap_err().to_string()
    }

    #[test]
    fn loops_are_refused_with_their_joints() {
        // a loop beside a valid chain, and chains reaching into the loop
        let xml = urdf(
            &["r", "s", "c1", "c2"],
            &[("rs", "r", "s"), ("j12", "c1", "c2"), ("j21", "c2", "c1")],
        );
        for (base, tip) in [(Some("c1"), None), (None, Some("c1")), (None, None)] {
            let e = err(&xml, base, tip);
            assert!(
                e.contains(r#"["j12", "j21"] form a loop"#)
                    && e.contains(r#""c1" -> "c2" -> "c1""#),
                "{e}"
            );
        }
        // a joint that is its own parent
        let e = err(&urdf(&["a"], &[("self", "a", "a")]), None, None);
        assert!(e.contains(r#"["self"] form a loop "a" -> "a""#), "{e}");
        // a long loop is found in linear time
        let n = 20_000;
        let names: Vec<String> = (0..n).map(|k| format!("l{k}")).collect();
        let joints: Vec<(String, &str, &str)> = (0..n)
            .map(|k| {
                (
                    format!("j{k}"),
                    names[k].as_str(),
                    names[(k + 1) % n].as_str(),
                )
            })
            .collect();
        let refs: Vec<&str> = names.iter().map(String::as_str).collect();
        let jr: Vec<(&str, &str, &str)> = joints
            .iter()
            .map(|(a, b, c)| (a.as_str(), *b, *c))
            .collect();
        assert!(err(&urdf(&refs, &jr), None, None).contains("form a loop"));
    }

    #[test]
    fn duplicate_names_are_refused() {
        let e = err(&urdf(&["a", "b", "a"], &[("j", "a", "b")]), None, None);
        assert!(
            e.contains(r#"two links are named "a" (lines 1 and 1)"#),
            "{e}"
        );
        let xml = urdf(&["a", "b", "c"], &[("j", "a", "b"), ("j", "b", "c")]);
        assert!(err(&xml, None, None).contains(r#"two joints are named "j""#));
        let xml = urdf(&["a", "b", "c"], &[("j1", "a", "c"), ("j2", "b", "c")]);
        assert!(err(&xml, None, None).contains(r#"("j1" and "j2")"#));
    }

    #[test]
    fn empty_robot_and_limits() {
        assert!(err(r#"<robot name="r"/>"#, None, None).contains("no <link>"));
        let lim = |l: &str| {
            format!(
                r#"<robot name="r"><link name="a"/><link name="b"/><joint name="j" type="revolute">
                <parent link="a"/><child link="b"/>{l}</joint></robot>"#
            )
        };
        // a locked joint (lower = upper) is a joint with that limit
        let u = chain_from_urdf(
            &lim(r#"<limit lower="0" upper="0" effort="1" velocity="1"/>"#),
            None,
            None,
        )
        .unwrap();
        assert_eq!((u.chain.lower(), u.chain.upper()), (&[0.0][..], &[0.0][..]));
        assert!(err(&lim(""), None, None).contains("has no <limit"));
        // lower > upper: unbounded, as Bullet reads it
        let u = chain_from_urdf(&lim(r#"<limit lower="1" upper="0"/>"#), None, None).unwrap();
        assert_eq!(u.chain.upper(), [f64::INFINITY]);
    }
}
