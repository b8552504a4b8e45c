//! SRDF, the semantic description beside a URDF
//! (<http://wiki.ros.org/srdf/review>): planning `<group>`s (a `<chain base_link
//! tip_link>`, a list of `<joint name>`s, or other `<group name>`s),
//! `<group_state name group>` configurations of `<joint name value>`s, and
//! `<disable_collisions link1 link2 reason>` pairs. Everything else (end
//! effectors, virtual joints, passive joints) is skipped.

use super::bad;
use super::read::line_at;
use crate::error::Result;
use roxmltree::{Document, Node};

/// A planning group as written.
#[derive(Debug, Clone, Default)]
pub(super) struct Group {
    pub name: String,
    pub chains: Vec<(String, String)>,
    pub joints: Vec<String>,
    pub subgroups: Vec<String>,
}

/// A named configuration: `(joint, value)` pairs of single-valued joints.
#[derive(Debug, Clone)]
pub(super) struct State {
    pub name: String,
    pub values: Vec<(String, f64)>,
}

/// A URDF joint's `(parent link, child link, depth of the child in the tree)`.
pub(super) type JointLinks = (String, String, usize);

/// What an SRDF says about a robot.
#[derive(Debug, Clone, Default)]
pub(super) struct Srdf {
    pub groups: Vec<Group>,
    pub states: Vec<State>,
    pub disabled: Vec<(String, String, String)>,
}

fn srdf_bad(message: String) -> crate::error::Error {
    bad(format!("srdf: {message}"))
}

/// The child elements of `n` named `tag`.
fn elements<'a, 'i>(n: Node<'a, 'i>, tag: &'static str) -> Vec<Node<'a, 'i>> {
    n.children()
        .filter(|c| c.is_element() && c.tag_name().name() == tag)
        .collect()
}

fn attr<'a>(xml: &str, n: Node<'a, '_>, name: &str) -> Result<&'a str> {
    n.attribute(name).ok_or_else(|| {
        srdf_bad(format!(
            "<{}> on line {} has no {name}=\"...\"",
            n.tag_name().name(),
            line_at(xml, n.range().start)
        ))
    })
}

/// Reads the SRDF text `xml`.
///
/// # Errors
/// Malformed XML, a root other than `<robot>`, a group, state or pair without
/// its names, a state value that is not a number; the message names the line.
pub(super) fn read_srdf(xml: &str) -> Result<Srdf> {
    let text = xml.trim_start_matches('\u{feff}');
    let doc = Document::parse(text)
        .map_err(|e| srdf_bad(format!("cannot read: not well-formed XML: {e}")))?;
    let root = doc.root_element();
    if root.tag_name().name() != "robot" {
        return Err(srdf_bad(format!(
            "the root element is <{}>, expected <robot>",
            root.tag_name().name()
        )));
    }
    let mut out = Srdf::default();
    for g in elements(root, "group") {
        let mut group = Group {
            name: attr(text, g, "name")?.to_string(),
            ..Group::default()
        };
        for c in elements(g, "chain") {
            group.chains.push((
                attr(text, c, "base_link")?.to_string(),
                attr(text, c, "tip_link")?.to_string(),
            ));
        }
        for j in elements(g, "joint") {
            group.joints.push(attr(text, j, "name")?.to_string());
        }
        for s in elements(g, "group") {
            group.subgroups.push(attr(text, s, "name")?.to_string());
        }
        out.groups.push(group);
    }
    for s in elements(root, "group_state") {
        let mut state = State {
            name: attr(text, s, "name")?.to_string(),
            values: Vec::new(),
        };
        for j in elements(s, "joint") {
            let value = attr(text, j, "value")?;
            let mut words = value.split_whitespace();
            // multi-valued (planar, floating) joints are not chain joints
            if let (Some(v), None) = (words.next(), words.next()) {
                let v: f64 = v
                    .parse()
                    .ok()
                    .filter(|v: &f64| v.is_finite())
                    .ok_or_else(|| {
                        srdf_bad(format!(
                        "group_state {:?} (line {}): joint value {value:?} is not a finite number",
                        state.name,
                        line_at(text, j.range().start)
                    ))
                    })?;
                state.values.push((attr(text, j, "name")?.to_string(), v));
            }
        }
        out.states.push(state);
    }
    for d in elements(root, "disable_collisions") {
        out.disabled.push((
            attr(text, d, "link1")?.to_string(),
            attr(text, d, "link2")?.to_string(),
            d.attribute("reason").unwrap_or_default().to_string(),
        ));
    }
    Ok(out)
}

impl Srdf {
    /// The chain `(base_link, tip_link)` of group `name` (its own `<chain>`, or the
    /// joints of it and its subgroups); joints are mapped onto links by `links_of`
    /// (a joint's `(parent, child, depth of the child)`).
    pub(super) fn group_chain(
        &self,
        name: &str,
        links_of: &dyn Fn(&str) -> Option<JointLinks>,
    ) -> Result<(String, String)> {
        let names: Vec<&str> = self.groups.iter().map(|g| g.name.as_str()).collect();
        let group = self.groups.iter().find(|g| g.name == name).ok_or_else(|| {
            srdf_bad(format!(
                "group: no group named {name:?}; the groups are {names:?}"
            ))
        })?;
        if let [(b, t)] = &group.chains[..] {
            return Ok((b.clone(), t.clone()));
        }
        let mut joints = Vec::new();
        self.joints_of(group, &mut joints, 0)?;
        let mut placed = Vec::new();
        for j in &joints {
            placed.push(links_of(j).ok_or_else(|| {
                srdf_bad(format!(
                    "group {name:?}: joint {j:?} is not a joint of the URDF"
                ))
            })?);
        }
        let first = placed.iter().min_by_key(|p| p.2);
        let last = placed.iter().max_by_key(|p| p.2);
        match (first, last, group.chains.len()) {
            (Some(f), Some(l), 0) => Ok((f.0.clone(), l.1.clone())),
            _ => Err(srdf_bad(format!(
                "group {name:?} is not one serial chain (it has {} <chain>s and {} joints); \
                 choose base_link= and tip_link= instead",
                group.chains.len(),
                joints.len()
            ))),
        }
    }

    fn joints_of(&self, g: &Group, out: &mut Vec<String>, depth: usize) -> Result<()> {
        if depth > self.groups.len() {
            return Err(srdf_bad(format!(
                "group {:?}: its subgroups form a loop",
                g.name
            )));
        }
        out.extend(g.joints.iter().cloned());
        for s in &g.subgroups {
            if let Some(sub) = self.groups.iter().find(|x| &x.name == s) {
                self.joints_of(sub, out, depth + 1)?;
            }
        }
        Ok(())
    }
}
