//! The shapes of a URDF link, kept as data: each `<visual>` and `<collision>`
//! (<http://wiki.ros.org/urdf/XML/link>) with its `<origin>` (in the link's frame),
//! its `<geometry>` (`box size`, `cylinder radius length`, `sphere radius`,
//! `capsule radius length` (URDF 1.1 readers take it; urdfdom has it), or `mesh
//! filename scale`) and, for visuals, the `rgba` of its `<material>` (its own
//! `<color>`, else the robot-level `<material>` of that name). Meshes are not
//! loaded: a shape keeps the mesh's URI as written, resolved later
//! ([`super::resolve`]). A shape that cannot be read — no `<geometry>`, a kind
//! this module does not know, malformed numbers — is skipped, as urdfdom skips
//! it: it has no kinematic meaning, so it never refuses the document.

use super::bad;
use super::read::{child, numbers, optional_number, read_origin};
use crate::error::Result;
use crate::math::Pose;
use roxmltree::Node;
use std::collections::BTreeMap;

/// A geometric primitive or a mesh, in its own frame (URDF's conventions:
/// cylinders and capsules along z, centred at the origin; lengths in metres).
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// Full side lengths.
    Box {
        size: [f64; 3],
    },
    Cylinder {
        radius: f64,
        length: f64,
    },
    Sphere {
        radius: f64,
    },
    /// A cylinder of `length` with hemispherical caps of `radius` added at both ends.
    Capsule {
        radius: f64,
        length: f64,
    },
    /// A mesh file (resolved path, or the URI as written when it was not found),
    /// scaled per axis.
    Mesh {
        filename: String,
        scale: [f64; 3],
    },
}

impl Shape {
    /// The shape's kind as written in URDF (`"box"`, `"cylinder"`, ...).
    pub fn kind(&self) -> &'static str {
        match self {
            Shape::Box { .. } => "box",
            Shape::Cylinder { .. } => "cylinder",
            Shape::Sphere { .. } => "sphere",
            Shape::Capsule { .. } => "capsule",
            Shape::Mesh { .. } => "mesh",
        }
    }
}

/// One `<visual>` or `<collision>` as written: its pose in the link's frame.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct ShapeSpec {
    pub name: Option<String>,
    pub origin: Pose,
    pub shape: Shape,
    pub rgba: Option<[f64; 4]>,
}

/// The robot-level `<material name>` colours.
pub(super) type Materials = BTreeMap<String, [f64; 4]>;

/// The `rgba` of a `<material>` element's `<color>`, if it has a well-formed one.
fn color(material: Node<'_, '_>) -> Option<[f64; 4]> {
    child(material, "color")
        .and_then(|c| c.attribute("rgba"))
        .and_then(numbers::<4>)
}

/// The colours of the robot's top-level `<material>` elements (malformed colours
/// are skipped: a colour has no kinematic meaning).
pub(super) fn read_materials(robot: Node<'_, '_>) -> Materials {
    robot
        .children()
        .filter(|n| n.is_element() && n.tag_name().name() == "material")
        .filter_map(|m| Some((m.attribute("name")?.to_string(), color(m)?)))
        .collect()
}

/// The `(visuals, collisions)` of the `<link>` element `link` (those that can be
/// read); `line` finds a node's line and `at` names the link.
pub(super) fn read_link_shapes(
    link: Node<'_, '_>,
    materials: &Materials,
    line: &dyn Fn(Node<'_, '_>) -> usize,
    at: &dyn Fn() -> String,
    version: (u32, u32),
) -> (Vec<ShapeSpec>, Vec<ShapeSpec>) {
    let (mut visuals, mut collisions) = (Vec::new(), Vec::new());
    for node in link.children().filter(Node::is_element) {
        let tag = node.tag_name().name();
        let out = match tag {
            "visual" => &mut visuals,
            "collision" => &mut collisions,
            _ => continue,
        };
        let here = || format!("{} <{tag}> (line {})", at(), line(node));
        let Ok(Some(shape)) = read_geometry(node, &here) else {
            continue;
        };
        let origin = match child(node, "origin").map(|o| read_origin(o, &here, version)) {
            Some(Ok(o)) => o,
            None => Pose::IDENTITY,
            Some(Err(_)) => continue,
        };
        let rgba = match (tag, child(node, "material")) {
            ("visual", Some(m)) => color(m).or_else(|| {
                m.attribute("name")
                    .and_then(|name| materials.get(name).copied())
            }),
            _ => None,
        };
        out.push(ShapeSpec {
            name: node.attribute("name").map(str::to_string),
            origin,
            shape,
            rgba,
        });
    }
    (visuals, collisions)
}

/// The shape in the `<geometry>` of `node`; `None` without a known one.
fn read_geometry(node: Node<'_, '_>, at: &dyn Fn() -> String) -> Result<Option<Shape>> {
    let Some(g) = child(node, "geometry") else {
        return Ok(None);
    };
    let Some(s) = g.children().find(Node::is_element) else {
        return Ok(None);
    };
    let tag = s.tag_name().name();
    let num = |attr: &str| -> Result<f64> {
        let v = optional_number(Some(s), attr, f64::NAN).map_err(|text| {
            bad(format!(
                "cannot read {}: <{tag} {attr}=\"{text}\">: expected a finite number",
                at()
            ))
        })?;
        // NaN (absent) or negative
        if v.is_nan() || v < 0.0 {
            return Err(bad(format!(
                "cannot read {}: <{tag}> needs {attr}=\"...\" (a number >= 0)",
                at()
            )));
        }
        Ok(v)
    };
    let vec3 = |attr: &str, default: Option<[f64; 3]>| -> Result<[f64; 3]> {
        match (s.attribute(attr), default) {
            (None, Some(d)) => Ok(d),
            (text, _) => text.and_then(numbers::<3>).ok_or_else(|| {
                bad(format!(
                    "cannot read {}: <{tag} {attr}=\"{}\">: expected 3 finite numbers",
                    at(),
                    text.unwrap_or_default()
                ))
            }),
        }
    };
    Ok(Some(match tag {
        "box" => Shape::Box {
            size: vec3("size", None)?,
        },
        "cylinder" => Shape::Cylinder {
            radius: num("radius")?,
            length: num("length")?,
        },
        "capsule" => Shape::Capsule {
            radius: num("radius")?,
            length: num("length")?,
        },
        "sphere" => Shape::Sphere {
            radius: num("radius")?,
        },
        "mesh" => match s.attribute("filename") {
            Some(f) if !f.trim().is_empty() => Shape::Mesh {
                filename: f.trim().to_string(),
                scale: vec3("scale", Some([1.0; 3]))?,
            },
            _ => return Ok(None),
        },
        _ => return Ok(None),
    }))
}
