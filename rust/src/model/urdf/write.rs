//! URDF out: any chain (DH or general, with base and tool) as a URDF document
//! that urdfdom (ROS, RViz, Pinocchio) and this crate's reader load to the same
//! forward kinematics.
//!
//! Each joint `i` becomes a `<joint>` from link `i-1` to link `i` whose `<origin>`
//! is the constant part before the motion and whose `<axis>` the motion's
//! direction. A DH row `A_i = Rz(θ) Tz(d) · M(q) · Tx(a) Rx(α)` (standard; `M` the
//! motion about or along z, which commutes with `Rz(θ) Tz(d)`) puts `Tx(a) Rx(α)`
//! at the start of the next joint's origin (or of the tool joint), so link `i`'s
//! frame is the DH frame `i` times `(Tx(a_i) Rx(α_i))⁻¹`; a modified row
//! `Rx(α) Tx(a) Rz(θ) Tz(d) · M(q)` is one joint exactly. A base other than the
//! identity is a fixed joint from a root link `world`; the tip and tool a fixed
//! joint to a link `tool`. Orientations are written as roll-pitch-yaw, every
//! number with the digits that read back to the same `f64`.
//!
//! URDF has no infinity: unbounded limits of prismatic (and one-sided revolute)
//! joints are written as `±f64::MAX`, which the reader takes as unbounded; a
//! revolute joint unbounded on both sides is `continuous`. urdfdom requires a
//! `<limit>`'s `effort` and `velocity` and reads neither `inf` nor `nan`: those
//! not known (NaN) are written as `f64::MAX`, which urdfdom and Pinocchio read as
//! a limit that never binds (Pinocchio's own "no limit" is infinity) and this
//! crate's reader as not known; 0 would read as a joint that cannot move.

use super::info::ArmInfo;
use super::links::LinkShape;
use super::shapes::Shape;
use crate::math::Pose;
use crate::model::{Chain, Convention, JointKind};
use nalgebra::Rotation3;
use std::fmt::Write;

/// `Tx(a) Rx(α)`.
fn tx_rx(a: f64, alpha: f64) -> Pose {
    let (s, c) = alpha.sin_cos();
    Pose {
        x: [1.0, 0.0, 0.0],
        y: [0.0, c, s],
        z: [0.0, -s, c],
        translation: [a, 0.0, 0.0],
    }
}

/// `Rz(θ) Tz(d)`.
fn rz_tz(theta: f64, d: f64) -> Pose {
    let (s, c) = theta.sin_cos();
    Pose {
        x: [c, s, 0.0],
        y: [-s, c, 0.0],
        z: [0.0, 0.0, 1.0],
        translation: [0.0, 0.0, d],
    }
}

/// The joints as `(kind, origin, axis)`, the transform from the last link to the
/// tool point, and per chain frame the URDF link frame's pose in it.
type Written = (Vec<(JointKind, Pose, [f64; 3])>, Pose, Vec<Pose>);

fn urdf_joints(chain: &Chain) -> Written {
    let z = [0.0, 0.0, 1.0];
    let n = chain.dof();
    match (chain.dh_rows(), chain.joints()) {
        (Some(rows), _) if chain.convention() == Convention::Modified => {
            let joints = rows
                .iter()
                // Rx(α) Tx(a) = Tx(a) Rx(α): a translation along the rotation's axis
                .map(|r| (r.kind, tx_rx(r.a, r.alpha).compose(&rz_tz(r.theta, r.d)), z))
                .collect();
            (joints, chain.tool(), vec![Pose::IDENTITY; n + 1])
        }
        (Some(rows), _) => {
            let mut prev = Pose::IDENTITY;
            let mut joints = Vec::new();
            let mut link_in_frame = vec![Pose::IDENTITY];
            for r in rows {
                joints.push((r.kind, prev.compose(&rz_tz(r.theta, r.d)), z));
                prev = tx_rx(r.a, r.alpha);
                link_in_frame.push(prev.inverse());
            }
            (joints, prev.compose(&chain.tool()), link_in_frame)
        }
        (None, joints) => {
            let joints = joints
                .unwrap_or(&[])
                .iter()
                .map(|j| (j.kind, j.origin, j.axis))
                .collect();
            (
                joints,
                chain.tip().compose(&chain.tool()),
                vec![Pose::IDENTITY; chain.joint_count() + 1],
            )
        }
    }
}

/// `v` with the shortest digits that read back to it (`{:?}`), `±f64::MAX` for
/// the infinities.
fn num(v: f64) -> String {
    let v = if v.is_infinite() {
        f64::MAX.copysign(v)
    } else {
        v
    };
    format!("{v:?}")
}

fn nums(v: &[f64]) -> String {
    v.iter().map(|x| num(*x)).collect::<Vec<_>>().join(" ")
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn origin(p: &Pose) -> String {
    let (r, pch, y) = Rotation3::from_matrix_unchecked(p.rotation()).euler_angles();
    format!(
        r#"<origin xyz="{}" rpy="{}"/>"#,
        nums(&p.translation),
        nums(&[r, pch, y])
    )
}

fn shape_xml(tag: &str, s: &LinkShape, at: &Pose) -> String {
    let geometry = match &s.shape {
        Shape::Box { size } => format!(r#"<box size="{}"/>"#, nums(size)),
        Shape::Cylinder { radius, length } => {
            format!(
                r#"<cylinder radius="{}" length="{}"/>"#,
                num(*radius),
                num(*length)
            )
        }
        Shape::Capsule { radius, length } => {
            format!(
                r#"<capsule radius="{}" length="{}"/>"#,
                num(*radius),
                num(*length)
            )
        }
        Shape::Sphere { radius } => format!(r#"<sphere radius="{}"/>"#, num(*radius)),
        Shape::Mesh { filename, scale } => format!(
            r#"<mesh filename="{}" scale="{}"/>"#,
            escape(filename),
            nums(scale)
        ),
    };
    let material = match (tag, s.rgba) {
        ("visual", Some(c)) => format!(
            r#"<material name=""><color rgba="{}"/></material>"#,
            nums(&c)
        ),
        _ => String::new(),
    };
    let name = s
        .name
        .as_ref()
        .map(|n| format!(r#" name="{}""#, escape(n)))
        .unwrap_or_default();
    format!(
        "    <{tag}{name}>{}<geometry>{geometry}</geometry>{material}</{tag}>\n",
        origin(&at.compose(&s.origin))
    )
}

/// A name not in `taken`: `want`, else `want_2`, `want_3`, ...
fn unique(want: &str, taken: &[String]) -> String {
    let mut name = want.to_string();
    let mut k = 1;
    while taken.contains(&name) {
        k += 1;
        name = format!("{want}_{k}");
    }
    name
}

/// The URDF text of `chain` with `joint_names` (one per joint) and the links and
/// limits of `info` (`link_names`: one per chain frame).
///
/// # Examples
/// ```
/// use arm5dof::urdf::{chain_from_urdf, info::ArmInfo, write::write_urdf};
/// let arm = arm5dof::Chain::paper_arm();
/// let names: Vec<String> = (1..=5).map(|i| format!("q{i}")).collect();
/// let info = ArmInfo {
///     link_names: (0..=5).map(|i| format!("l{i}")).collect(),
///     ..ArmInfo::default()
/// };
/// let text = write_urdf(&arm, &names, "paper", &info);
/// let back = chain_from_urdf(&text, None, None).unwrap();
/// let q = [0.3, 50.0, 0.2, 0.1, 0.4];
/// let (a, b) = (arm.fk(&q).unwrap(), back.chain.fk(&q).unwrap());
/// assert!((0..3).all(|k| (a.translation[k] - b.translation[k]).abs() < 1e-12));
/// ```
/// The `type="..."` attribute and the `<limit>` of a joint of kind `kind` that
/// takes independent joint `i`'s limits. The URDF specification requires
/// `effort` and `velocity` on the `<limit>` of revolute and prismatic joints
/// (urdfdom refuses the file without them). An unknown limit (NaN) is written as
/// `f64::MAX` there (see the module documentation), and omitted from a
/// continuous joint's `<limit>` (none is needed there).
fn joint_type_limit(chain: &Chain, info: &ArmInfo, kind: JointKind, i: usize) -> (String, String) {
    let (lo, hi) = (chain.lower()[i], chain.upper()[i]);
    let continuous = kind == JointKind::Revolute && lo.is_infinite() && hi.is_infinite();
    let ty = match (kind, continuous) {
        (_, true) => "continuous",
        (JointKind::Revolute, false) => "revolute",
        (JointKind::Prismatic, _) => "prismatic",
    };
    let known = |v: Option<&f64>| v.copied().filter(|x| !x.is_nan());
    let (effort, velocity) = (known(info.effort.get(i)), known(info.velocity.get(i)));
    let limit = if continuous {
        let attr = |name: &str, v: Option<f64>| {
            v.map_or(String::new(), |v| format!(r#" {name}="{}""#, num(v)))
        };
        let attrs = attr("effort", effort) + &attr("velocity", velocity);
        if attrs.is_empty() {
            String::new()
        } else {
            format!("<limit{attrs}/>")
        }
    } else {
        format!(
            r#"<limit lower="{}" upper="{}" effort="{}" velocity="{}"/>"#,
            num(lo),
            num(hi),
            num(effort.unwrap_or(f64::MAX)),
            num(velocity.unwrap_or(f64::MAX))
        )
    };
    (format!(r#"type="{ty}""#), limit)
}

pub fn write_urdf(
    chain: &Chain,
    joint_names: &[String],
    robot_name: &str,
    info: &ArmInfo,
) -> String {
    let (joints, post, link_in_frame) = urdf_joints(chain);
    let n = joints.len();
    let links = &info.link_names;
    let mut out = String::new();
    let _ = writeln!(out, r#"<?xml version="1.0"?>"#);
    let _ = writeln!(out, r#"<robot name="{}">"#, escape(robot_name));
    let base = chain.base();
    let mut taken: Vec<String> = links.iter().chain(joint_names).cloned().collect();
    if base != Pose::IDENTITY {
        let world = unique("world", &taken);
        taken.push(world.clone());
        let joint = unique("world_joint", &taken);
        taken.push(joint.clone());
        let _ = writeln!(out, r#"  <link name="{}"/>"#, escape(&world));
        let _ = writeln!(
            out,
            r#"  <joint name="{}" type="fixed"><parent link="{}"/><child link="{}"/>{}</joint>"#,
            escape(&joint),
            escape(&world),
            escape(&links[0]),
            origin(&base)
        );
    }
    for (k, link) in links.iter().enumerate().take(n + 1) {
        let at = link_in_frame[k].inverse();
        let _ = writeln!(out, r#"  <link name="{}">"#, escape(link));
        for s in info.visuals.iter().filter(|s| s.frame == k) {
            out += &shape_xml("visual", s, &at);
        }
        for s in info.collisions.iter().filter(|s| s.frame == k) {
            out += &shape_xml("collision", s, &at);
        }
        let _ = writeln!(out, "  </link>");
    }
    let source_of = |k: usize| chain.coupling().map_or(k, |c| c[k].source);
    let mimic_at = |k: usize| info.mimic.iter().find(|m| m.index == k);
    for (k, (kind, o, axis)) in joints.iter().enumerate() {
        let i = source_of(k);
        let (name, mimic) = match mimic_at(k) {
            Some(m) => (
                m.name.as_str(),
                format!(
                    r#"<mimic joint="{}" multiplier="{}" offset="{}"/>"#,
                    escape(&joint_names[m.source]),
                    num(m.multiplier),
                    num(m.offset)
                ),
            ),
            None => (joint_names[i].as_str(), String::new()),
        };
        let _ = writeln!(
            out,
            r#"  <joint name="{}" {}><parent link="{}"/><child link="{}"/>{}<axis xyz="{}"/>{}{mimic}</joint>"#,
            escape(name),
            joint_type_limit(chain, info, *kind, i).0,
            escape(&links[k]),
            escape(&links[k + 1]),
            origin(o),
            nums(axis),
            joint_type_limit(chain, info, *kind, i).1,
        );
    }
    // An independent joint only mimic joints follow (a finger's twin beyond the
    // chain) is written as a joint on a link of its own below the base, so that
    // the mimics have a joint to name.
    for (i, name) in joint_names.iter().enumerate().take(chain.dof()) {
        let on_chain = (0..n).any(|k| source_of(k) == i && mimic_at(k).is_none());
        if on_chain {
            continue;
        }
        let link = unique(&format!("{name}_link"), &taken);
        taken.push(link.clone());
        let kind = chain.joint_kinds()[i];
        let (ty, limit) = joint_type_limit(chain, info, kind, i);
        let _ = writeln!(out, r#"  <link name="{}"/>"#, escape(&link));
        let _ = writeln!(
            out,
            r#"  <joint name="{}" {ty}><parent link="{}"/><child link="{}"/><axis xyz="0 0 1"/>{limit}</joint>"#,
            escape(name),
            escape(&links[0]),
            escape(&link),
        );
    }
    if post != Pose::IDENTITY {
        let tool = unique("tool", &taken);
        taken.push(tool.clone());
        let joint = unique("tool_joint", &taken);
        let _ = writeln!(out, r#"  <link name="{}"/>"#, escape(&tool));
        let _ = writeln!(
            out,
            r#"  <joint name="{}" type="fixed"><parent link="{}"/><child link="{}"/>{}</joint>"#,
            escape(&joint),
            escape(&links[n]),
            escape(&tool),
            origin(&post)
        );
    }
    out + "</robot>\n"
}
