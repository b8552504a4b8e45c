//! Which chain frame each link of a URDF moves with, and its shapes there.
//!
//! The chain's frames are the base link (frame 0) and the child link of each
//! movable joint (frame `i` after joint `i`). A link joined to one of them by
//! fixed joints — on the chain between two movable joints, after the last one up
//! to the tip and beyond, or hanging off the chain (a sensor, a hand) — moves
//! rigidly with it: its shapes are placed on that frame, the fixed joints' origins
//! composed into each shape's origin. Links below a movable joint that is not on
//! the chain (a gripper's fingers beyond the tip) move with joints the arm does
//! not have and carry no shapes on the arm.

use super::read::{JointSpec, JointType, Link};
use super::shapes::{Shape, ShapeSpec};
use super::Tree;
use crate::math::Pose;
use std::collections::{BTreeMap, VecDeque};

/// One visual or collision shape placed on the arm.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkShape {
    /// The URDF link it belongs to.
    pub link: String,
    /// The chain frame it moves with: 0 the base link, `i` the child link of
    /// movable joint `i`.
    pub frame: usize,
    /// The shape's pose in that frame.
    pub origin: Pose,
    pub shape: Shape,
    /// The material colour (visuals only), each channel in `[0, 1]`.
    pub rgba: Option<[f64; 4]>,
    /// The element's `name`, if it has one.
    pub name: Option<String>,
}

/// The arm's link names (one per chain frame) and its placed shapes.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ArmLinks {
    pub names: Vec<String>,
    pub visuals: Vec<LinkShape>,
    pub collisions: Vec<LinkShape>,
}

/// The links rigidly attached to each chain frame: `(link, frame, link frame in
/// that chain frame)`, chain links first (base to tip), then the attached ones in
/// breadth-first order.
fn attached<'r>(
    tree: &Tree<'r>,
    path: &[&'r JointSpec],
    base: &'r str,
) -> Vec<(&'r str, usize, Pose)> {
    let mut placed: Vec<(&str, usize, Pose)> = vec![(base, 0, Pose::IDENTITY)];
    let (mut frame, mut acc) = (0, Pose::IDENTITY);
    for j in path {
        if j.kind == JointType::Fixed {
            acc = acc.compose(&j.origin);
        } else {
            frame += 1;
            acc = Pose::IDENTITY;
        }
        placed.push((&j.child, frame, acc));
    }
    let mut seen: BTreeMap<&str, ()> = placed.iter().map(|(l, _, _)| (*l, ())).collect();
    let mut queue: VecDeque<(&str, usize, Pose)> = placed.iter().copied().collect();
    while let Some((link, frame, at)) = queue.pop_front() {
        for &c in tree.children.get(link).into_iter().flatten() {
            let j = &tree.robot.joints[tree.parent_joint[c]];
            if j.kind != JointType::Fixed || seen.insert(c, ()).is_some() {
                continue;
            }
            let entry = (c, frame, at.compose(&j.origin));
            placed.push(entry);
            queue.push_back(entry);
        }
    }
    placed
}

/// The arm's links for the chain `path` from `base`; `resolve` maps a mesh URI
/// to the file it names.
pub(super) fn place_links<'r>(
    tree: &Tree<'r>,
    path: &[&'r JointSpec],
    base: &'r str,
    resolve: &dyn Fn(&str) -> String,
) -> ArmLinks {
    let by_name: BTreeMap<&str, &Link> = tree
        .robot
        .links
        .iter()
        .map(|l| (l.name.as_str(), l))
        .collect();
    let mut names = vec![base.to_string()];
    names.extend(
        path.iter()
            .filter(|j| j.kind != JointType::Fixed)
            .map(|j| j.child.clone()),
    );
    let mut out = ArmLinks {
        names,
        ..ArmLinks::default()
    };
    for (link, frame, at) in attached(tree, path, base) {
        let Some(l) = by_name.get(link) else { continue };
        let place = |s: &ShapeSpec| LinkShape {
            link: link.to_string(),
            frame,
            origin: at.compose(&s.origin),
            shape: match &s.shape {
                Shape::Mesh { filename, scale } => Shape::Mesh {
                    filename: resolve(filename),
                    scale: *scale,
                },
                other => other.clone(),
            },
            rgba: s.rgba,
            name: s.name.clone(),
        };
        out.visuals.extend(l.visuals.iter().map(place));
        out.collisions.extend(l.collisions.iter().map(place));
    }
    out
}
