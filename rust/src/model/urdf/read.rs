//! The kinematic content of a URDF document: links and joints, with the lines
//! they are written on.
//!
//! The XML is parsed by `roxmltree`, which reads nested elements iteratively into a
//! flat list of nodes: a document nested arbitrarily deep costs memory in
//! proportion to its length, never stack. Only what defines the kinematic tree is
//! read (<http://wiki.ros.org/urdf/XML>): `<robot name version>`, each `<link
//! name>`, and each `<joint name type>` with its `<origin xyz rpy>` (or
//! `quat_xyzw` from URDF 1.1), `<parent link>`, `<child link>`, `<axis xyz>`,
//! `<limit lower upper effort velocity>` and `<mimic joint multiplier offset>`;
//! each link's `<visual>` and `<collision>` shapes are kept as data
//! ([`super::shapes`]). Everything else — inertials, textures, transmissions,
//! `<gazebo>`, unknown elements, comments — is skipped unread. Elements of the
//! xacro namespace refuse the document (it is a xacro file to expand); a comment
//! that mentions xacro does not.

use super::bad;
use super::shapes::{read_link_shapes, read_materials, Materials, ShapeSpec};
use crate::error::Result;
use crate::math::Pose;
use nalgebra::{Quaternion, UnitQuaternion};
use roxmltree::{Document, Node, ParsingOptions};

/// The kind of a URDF joint (its `type` attribute). Types that no serial chain
/// takes (`floating`, `planar`, and any other name) are kept as written: they
/// refuse only a chain they are on.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(super) enum JointType {
    Revolute,
    Continuous,
    Prismatic,
    Fixed,
    Other(String),
}

impl JointType {
    fn parse(name: &str) -> Self {
        match name {
            "revolute" => JointType::Revolute,
            "continuous" => JointType::Continuous,
            "prismatic" => JointType::Prismatic,
            "fixed" => JointType::Fixed,
            other => JointType::Other(other.to_string()),
        }
    }

    pub(super) fn as_str(&self) -> &str {
        match self {
            JointType::Revolute => "revolute",
            JointType::Continuous => "continuous",
            JointType::Prismatic => "prismatic",
            JointType::Fixed => "fixed",
            JointType::Other(name) => name,
        }
    }
}

/// A `<link>`: its name, where it starts (a byte offset, see [`line_at`]) and its
/// shapes, each in the link's frame.
#[derive(Debug, Clone)]
pub(super) struct Link {
    pub name: String,
    pub pos: usize,
    pub visuals: Vec<ShapeSpec>,
    pub collisions: Vec<ShapeSpec>,
}

/// A `<mimic joint multiplier offset>`: this joint's value is
/// `multiplier * q[joint] + offset` (defaults 1 and 0).
#[derive(Debug, Clone, PartialEq)]
pub(super) struct MimicSpec {
    pub joint: String,
    pub multiplier: f64,
    pub offset: f64,
}

/// A `<joint>` as written: every field defaulted as the specification says.
#[derive(Debug, Clone)]
pub(super) struct JointSpec {
    pub name: String,
    /// Where it starts (a byte offset, see [`line_at`]).
    pub pos: usize,
    pub kind: JointType,
    /// Parent link frame → joint frame.
    pub origin: Pose,
    pub parent: String,
    pub child: String,
    /// In the joint frame, as written (not normalised); default `(1, 0, 0)`.
    pub axis: [f64; 3],
    /// `[lower, upper]` of a `<limit>`, `None` without one.
    pub limit: Option<[f64; 2]>,
    /// `velocity` and `effort` of the `<limit>`, NaN where not given.
    pub velocity: f64,
    pub effort: f64,
    /// The joint a `<mimic>` follows.
    pub mimic: Option<MimicSpec>,
}

/// The links and joints of a URDF document, in document order.
#[derive(Debug, Clone)]
pub(super) struct Robot {
    pub name: String,
    pub links: Vec<Link>,
    pub joints: Vec<JointSpec>,
}

/// The `version` of `<robot>` as `(major, minor)`; 1.0 when absent or malformed
/// (as urdfdom reads it).
fn version(robot: Node<'_, '_>) -> (u32, u32) {
    robot
        .attribute("version")
        .and_then(|v| {
            let (a, b) = v.trim().split_once('.')?;
            Some((a.parse().ok()?, b.parse().ok()?))
        })
        .unwrap_or((1, 0))
}

/// The line of byte offset `pos` in `text` (1-based). Linear in `pos`: for
/// messages only.
pub(super) fn line_at(text: &str, pos: usize) -> usize {
    1 + text.as_bytes()[..pos.min(text.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
}

/// The caller's text and where the parsed part of it starts.
struct Source<'i> {
    xml: &'i str,
    start: usize,
}

impl Source<'_> {
    /// Where `node` starts in the caller's text.
    fn pos(&self, node: Node<'_, '_>) -> usize {
        self.start + node.range().start
    }

    /// The line where `node` starts, for messages.
    fn line(&self, node: Node<'_, '_>) -> usize {
        line_at(self.xml, self.pos(node))
    }
}

/// The most XML nodes (elements, text, comments) a description may have: a
/// robot's URDF has thousands; the bound keeps the parser's node list (tens of bytes a
/// node) from taking memory without end on generated input.
pub const MAX_NODES: u32 = 1 << 22;

/// Refuses a document with an element of the xacro namespace (or an undeclared
/// `xacro:` prefix), naming it and its line.
fn check_not_xacro(doc: &Source<'_>, parsed: &Document<'_>) -> Result<()> {
    let macro_node = parsed.descendants().find(|n| {
        // xacro's namespace is spelt several ways (ros.org/wiki/xacro, wiki.ros.org/xacro)
        n.is_element()
            && n.tag_name()
                .namespace()
                .is_some_and(|ns| ns.contains("xacro"))
    });
    match macro_node {
        Some(n) => Err(bad(format!(
            "this is a xacro file, not URDF: <xacro:{}> on line {}; expand it first \
             (Arm.from_urdf expands .xacro files with the xacro extra: pip install 'arm5dof[xacro]')",
            n.tag_name().name(),
            doc.line(n)
        ))),
        None => Ok(()),
    }
}

/// Reads the robot description `xml`. A byte-order mark and white space before
/// the XML declaration (which XML forbids) are skipped, as urdfdom skips them.
///
/// # Errors
/// Malformed XML, more than [`MAX_NODES`] nodes, a root element other than
/// `<robot>`, a link or joint without a name, a joint without a type, parent or
/// child, malformed or non-finite numbers; each message names the element and its
/// line.
pub(super) fn read_robot(xml: &str) -> Result<Robot> {
    let options = ParsingOptions {
        allow_dtd: true,
        nodes_limit: MAX_NODES,
        ..ParsingOptions::default()
    };
    let text = xml.trim_start_matches('\u{feff}').trim_start();
    let start = xml.len() - text.len();
    let parsed = Document::parse_with_options(text, options).map_err(|e| {
        let p = e.pos();
        // the message without its position in the parsed part (" at 4:1")
        let m = e.to_string();
        let what = m
            .strip_suffix(&format!(" at {p}"))
            .unwrap_or(&m)
            .to_string();
        if matches!(e, roxmltree::Error::NodesLimitReached) {
            return bad(format!(
                "cannot read: more than {MAX_NODES} XML nodes (a robot description has thousands)"
            ));
        }
        if matches!(&e, roxmltree::Error::UnknownNamespace(prefix, _) if prefix == "xacro") {
            return bad(format!(
                "this is a xacro file, not URDF: an <xacro:...> element on line {}; expand it first \
                 (Arm.from_urdf expands .xacro files with the xacro extra: pip install 'arm5dof[xacro]')",
                line_at(xml, start) - 1 + p.row as usize
            ));
        }
        bad(format!(
            "cannot read: not well-formed XML (line {}, column {}): {what}",
            line_at(xml, start) - 1 + p.row as usize,
            p.col
        ))
    })?;
    let doc = &Source { xml, start };
    check_not_xacro(doc, &parsed)?;
    let root = parsed.root_element();
    if root.tag_name().name() != "robot" {
        return Err(bad(format!(
            "cannot read: the root element is <{}>, expected <robot>",
            root.tag_name().name()
        )));
    }
    let version = version(root);
    let mut robot = Robot {
        name: root.attribute("name").unwrap_or_default().to_string(),
        links: Vec::new(),
        joints: Vec::new(),
    };
    let materials: Materials = read_materials(root);
    for node in root.children().filter(Node::is_element) {
        match node.tag_name().name() {
            "link" => {
                let name = required(doc, node, "name", "<link>")?.to_string();
                let at = || format!("link {name:?}");
                let (visuals, collisions) =
                    read_link_shapes(node, &materials, &|n| doc.line(n), &at, version);
                robot.links.push(Link {
                    name,
                    pos: doc.pos(node),
                    visuals,
                    collisions,
                });
            }
            "joint" => robot.joints.push(read_joint(doc, node, version)?),
            _ => {}
        }
    }
    Ok(robot)
}

/// The attribute `name` of `node`, which must be there.
fn required<'a>(doc: &Source<'_>, node: Node<'a, '_>, name: &str, what: &str) -> Result<&'a str> {
    node.attribute(name).ok_or_else(|| {
        bad(format!(
            "{what} on line {} has no {name}=\"...\"",
            doc.line(node)
        ))
    })
}

/// The first child element of `node` named `tag`.
pub(super) fn child<'a, 'i>(node: Node<'a, 'i>, tag: &str) -> Option<Node<'a, 'i>> {
    node.children()
        .find(|c| c.is_element() && c.tag_name().name() == tag)
}

fn read_joint(doc: &Source<'_>, node: Node<'_, '_>, version: (u32, u32)) -> Result<JointSpec> {
    let name = required(doc, node, "name", "<joint>")?.to_string();
    // for messages only: finding the line reads the text up to the node
    let at = || format!("joint {name:?} (line {})", doc.line(node));
    let kind = JointType::parse(required(doc, node, "type", &format!("joint {name:?}"))?);
    let link_of = |tag: &str| -> Result<String> {
        let c =
            child(node, tag).ok_or_else(|| bad(format!("{}: no <{tag} link=\"...\"/>", at())))?;
        required(doc, c, "link", &format!("<{tag}> of joint {name:?}")).map(str::to_string)
    };
    let (parent, child_link) = (link_of("parent")?, link_of("child")?);
    let origin = match child(node, "origin") {
        Some(o) => read_origin(o, &at, version)?,
        None => Pose::IDENTITY,
    };
    let axis = match child(node, "axis") {
        Some(a) => numbers::<3>(required(
            doc,
            a,
            "xyz",
            &format!("<axis> of joint {name:?}"),
        )?)
        .ok_or_else(|| malformed(&at(), "axis", "xyz", a))?,
        None => [1.0, 0.0, 0.0],
    };
    let limit_node = child(node, "limit");
    let limit = limit_node
        .map(|l| read_limit(l, &at, version))
        .transpose()?;
    let number = |n: Option<Node<'_, '_>>, tag: &str, attr: &str, default: f64| {
        optional_number(n, attr, default).map_err(|text| {
            bad(format!(
                "cannot read {}: <{tag} {attr}=\"{text}\">: expected a finite number",
                at()
            ))
        })
    };
    let velocity = not_given_at_max(number(limit_node, "limit", "velocity", f64::NAN)?);
    let effort = not_given_at_max(number(limit_node, "limit", "effort", f64::NAN)?);
    let mimic = match child(node, "mimic") {
        Some(m) => Some(MimicSpec {
            joint: required(doc, m, "joint", &format!("<mimic> of joint {name:?}"))?.to_string(),
            multiplier: number(Some(m), "mimic", "multiplier", 1.0)?,
            offset: number(Some(m), "mimic", "offset", 0.0)?,
        }),
        None => None,
    };
    Ok(JointSpec {
        name,
        pos: doc.pos(node),
        kind,
        origin,
        parent,
        child: child_link,
        axis,
        limit,
        velocity,
        effort,
        mimic,
    })
}

/// A velocity or effort limit of `f64::MAX` is "not known" (NaN): what the
/// writer puts where a limit is unknown, since urdfdom requires the attribute and
/// reads no infinity or NaN (`super::write`).
fn not_given_at_max(v: f64) -> f64 {
    if v == f64::MAX {
        f64::NAN
    } else {
        v
    }
}

/// The finite number in attribute `attr` of `node`, `default` when the node or
/// the attribute is absent; the text when it is not a finite number.
pub(super) fn optional_number(
    node: Option<Node<'_, '_>>,
    attr: &str,
    default: f64,
) -> std::result::Result<f64, String> {
    match node.and_then(|n| n.attribute(attr)) {
        None => Ok(default),
        Some(text) => match text.trim().parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(text.to_string()),
        },
    }
}

/// `K` finite numbers separated by white space, or `None`.
pub(super) fn numbers<const K: usize>(text: &str) -> Option<[f64; K]> {
    let mut out = [0.0_f64; K];
    let mut words = text.split_whitespace();
    for v in out.iter_mut() {
        *v = words.next()?.parse().ok()?;
    }
    (words.next().is_none() && out.iter().all(|v| v.is_finite())).then_some(out)
}

fn malformed(at: &str, tag: &str, attr: &str, node: Node<'_, '_>) -> crate::error::Error {
    bad(format!(
        "cannot read {at}: <{tag} {attr}=\"{}\">: expected {} finite numbers",
        node.attribute(attr).unwrap_or_default(),
        if attr == "quat_xyzw" { 4 } else { 3 }
    ))
}

/// `<origin xyz rpy>` (each default zero) or, from URDF 1.1, `<origin xyz
/// quat_xyzw>` (normalised; both orientations at once are an error).
pub(super) fn read_origin(
    o: Node<'_, '_>,
    at: &dyn Fn() -> String,
    version: (u32, u32),
) -> Result<Pose> {
    let vec3 = |attr: &str| -> Result<[f64; 3]> {
        match o.attribute(attr) {
            Some(text) => numbers::<3>(text).ok_or_else(|| malformed(&at(), "origin", attr, o)),
            None => Ok([0.0; 3]),
        }
    };
    let xyz = vec3("xyz")?;
    let quat = o.attribute("quat_xyzw").filter(|_| version >= (1, 1));
    let Some(text) = quat else {
        return Ok(Pose::from_xyz_rpy(xyz, vec3("rpy")?));
    };
    if o.attribute("rpy").is_some() {
        return Err(bad(format!(
            "{}: <origin> gives both rpy and quat_xyzw; give one of them",
            at()
        )));
    }
    let [x, y, z, w] =
        numbers::<4>(text).ok_or_else(|| malformed(&at(), "origin", "quat_xyzw", o))?;
    let q = Quaternion::new(w, x, y, z);
    // finite (`numbers`), so only the zero quaternion has no direction
    if q.norm() == 0.0 {
        return Err(bad(format!(
            "{}: <origin quat_xyzw=\"{text}\"> is not a rotation (zero quaternion)",
            at()
        )));
    }
    let r = UnitQuaternion::from_quaternion(q).to_rotation_matrix();
    Ok(Pose::from_parts(r.matrix(), xyz))
}

/// `[lower, upper]` of a `<limit>`: each default 0 before URDF 1.2, unbounded
/// (`∓inf`) from 1.2 (as urdfdom reads them); `±f64::MAX` is unbounded.
fn read_limit(l: Node<'_, '_>, at: &dyn Fn() -> String, version: (u32, u32)) -> Result<[f64; 2]> {
    let unbounded = version >= (1, 2);
    let mut out = [0.0; 2];
    for (k, attr) in ["lower", "upper"].into_iter().enumerate() {
        out[k] = match l.attribute(attr) {
            Some(text) => match text.trim().parse::<f64>() {
                // the largest float is how URDF writers (this crate's) spell "unbounded"
                Ok(v) if v.abs() == f64::MAX => v * f64::INFINITY,
                Ok(v) if !v.is_nan() => v,
                _ => {
                    return Err(bad(format!(
                        "cannot read {}: <limit {attr}=\"{text}\">: expected a number",
                        at()
                    )))
                }
            },
            None if unbounded => [f64::NEG_INFINITY, f64::INFINITY][k],
            None => 0.0,
        };
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_exactly_k_finite_values() {
        assert_eq!(numbers::<3>(" 1 2\t3 "), Some([1.0, 2.0, 3.0]));
        for bad in ["1 2", "1 2 3 4", "1 2 x", "1 2 nan", "1 inf 2", ""] {
            assert_eq!(numbers::<3>(bad), None, "{bad:?}");
        }
    }

    #[test]
    fn quaternion_origins_from_urdf_1_1() {
        let xml = |v: &str| {
            format!(
                r#"<robot name="r" version="{v}"><link name="a"/><link name="b"/>
                <joint name="j" type="fixed"><parent link="a"/><child link="b"/>
                <origin xyz="1 2 3" quat_xyzw="0 0 0.7071067811865476 0.7071067811865476"/>
                </joint></robot>"#
            )
        };
        let r = read_robot(&xml("1.1")).unwrap();
        let o = r.joints[0].origin;
        assert_eq!(o.translation, [1.0, 2.0, 3.0]);
        assert!(
            (o.x[1] - 1.0).abs() < 1e-15 && o.x[0].abs() < 1e-15,
            "{o:?}"
        );
        // URDF 1.0 ignores quat_xyzw, as urdfdom does
        assert_eq!(
            read_robot(&xml("1.0")).unwrap().joints[0].origin.x,
            [1.0, 0.0, 0.0]
        );
    }

    #[test]
    fn limits_default_by_version() {
        let xml = |v: &str, lim: &str| {
            format!(
                r#"<robot name="r" version="{v}"><link name="a"/><link name="b"/>
                <joint name="j" type="revolute"><parent link="a"/><child link="b"/>
                {lim}</joint></robot>"#
            )
        };
        let lim = |v, l| read_robot(&xml(v, l)).unwrap().joints[0].limit;
        assert_eq!(
            lim("1.0", r#"<limit effort="1" velocity="1"/>"#),
            Some([0.0, 0.0])
        );
        assert_eq!(
            lim("1.2", r#"<limit upper="2"/>"#),
            Some([f64::NEG_INFINITY, 2.0])
        );
        assert_eq!(lim("1.0", ""), None);
        let e = read_robot(&xml("1.0", r#"<limit lower="a"/>"#)).unwrap_err();
        assert!(e.to_string().contains(r#"<limit lower="a">"#), "{e}");
    }

    #[test]
    fn deep_nesting_costs_no_stack() {
        // a thread with a small stack: a recursive parser would overflow it
        let n = 200_000;
        let xml = format!(
            r#"<robot name="r"><link name="a"/>{}{}</robot>"#,
            "<x>".repeat(n),
            "</x>".repeat(n)
        );
        let links = std::thread::Builder::new()
            .stack_size(256 << 10)
            .spawn(move || read_robot(&xml).map(|r| r.links.len()))
            .unwrap()
            .join()
            .unwrap();
        assert_eq!(links.unwrap(), 1);
    }

    #[test]
    fn generated_input_is_bounded() {
        let xml = format!(
            r#"<robot name="r">{}</robot>"#,
            "<x/>".repeat(MAX_NODES as usize)
        );
        let e = read_robot(&xml).unwrap_err().to_string();
        assert!(e.contains("more than 4194304 XML nodes"), "{e}");
    }

    #[test]
    fn leading_white_space_and_line_numbers() {
        let xml =
            "\n\n<?xml version=\"1.0\"?>\n<robot name=\"r\">\n<link name=\"a\"/>\n<bad></robot>";
        let e = read_robot(xml).unwrap_err().to_string();
        assert!(e.contains("(line 6, column"), "{e}");
        let ok = xml.replace("<bad>", "");
        assert_eq!(line_at(&ok, read_robot(&ok).unwrap().links[0].pos), 5);
    }
}
