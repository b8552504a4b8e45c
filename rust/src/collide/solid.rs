//! A solid in its own frame, placed by a pose: its bounding sphere, its lowest
//! point along a direction, and the signed distance and overlap test of two.
//!
//! Spheres and capsules (a segment swept by a radius) and half-spaces are
//! computed here in closed form: the distance of two capsules is the distance
//! of their segments minus the radii (segments by Ericson, *Real-Time Collision
//! Detection*, 2005, §5.1.9), and a convex solid's signed distance to the
//! half-space `n·x <= offset` is `n·p − offset` at its point `p` lowest along
//! `n`. The yes/no of a sphere or capsule against a box is closed form too: the
//! distance of the segment to the box ([`segment_box_distance`]) against the
//! radius. Every other pair goes to parry (GJK for the yes/no and the distance,
//! EPA for the depth of convex overlaps); its yes/no only when the solids' own
//! boxes are not apart by the separating-axis test ([`boxes_apart`]).

use crate::math::dot;
use crate::math::Pose;
use parry3d_f64::math::{Mat3, Pose as PPose, Rot3, Vector};
use parry3d_f64::query;
use parry3d_f64::shape::SharedShape;

/// How a mesh file becomes a solid.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum MeshMode {
    /// The convex hull of its vertices: one GJK per pair, conservative (it
    /// covers the mesh and every cavity in it).
    Hull,
    /// The triangles as given, in a bounding-volume tree: exact surfaces,
    /// slower; a solid wholly inside a closed mesh touches no triangle and is
    /// not reported (as for coal's meshes).
    AsGiven,
}

/// A solid in its own frame.
#[derive(Clone)]
pub enum Solid {
    /// A ball about the origin.
    Sphere { radius: f64 },
    /// The segment from `(0, 0, -half)` to `(0, 0, half)` swept by `radius`.
    Capsule { half: f64, radius: f64 },
    /// The points `x` with `normal · x <= offset` (`normal` a unit vector).
    HalfSpace { normal: [f64; 3], offset: f64 },
    /// A box, cylinder, convex hull, triangle mesh or set of balls (parry's).
    Shape(SharedShape),
}

impl std::fmt::Debug for Solid {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Solid::Sphere { radius } => write!(f, "Sphere({radius})"),
            Solid::Capsule { half, radius } => write!(f, "Capsule({half}, {radius})"),
            Solid::HalfSpace { normal, offset } => write!(f, "HalfSpace({normal:?}, {offset})"),
            Solid::Shape(s) => write!(f, "Shape({:?})", s.shape_type()),
        }
    }
}

/// Our pose as parry's (a unit quaternion and a translation).
pub(crate) fn to_parry(p: &Pose) -> PPose {
    let v = |a: [f64; 3]| Vector::new(a[0], a[1], a[2]);
    let m = Mat3::from_cols(v(p.x), v(p.y), v(p.z));
    PPose::from_parts(v(p.translation), Rot3::from_mat3(&m))
}

/// A solid with what the checks need of it: its parry form (none for a
/// half-space) and its bounding sphere (centre in the solid's frame, radius;
/// infinite for a half-space).
#[derive(Debug, Clone)]
pub struct Placed {
    pub solid: Solid,
    pub(crate) parry: Option<SharedShape>,
    pub(crate) center: [f64; 3],
    pub(crate) bound: f64,
    /// The solid's box in its own frame (centre, half sides); `None` for a
    /// half-space.
    pub(crate) local_box: Option<([f64; 3], [f64; 3])>,
}

impl Placed {
    /// The solid with its parry form and bounding sphere.
    pub fn new(solid: Solid) -> Self {
        let (parry, center, bound) = match &solid {
            Solid::Sphere { radius } => (Some(SharedShape::ball(*radius)), [0.0; 3], *radius),
            Solid::Capsule { half, radius } => (
                Some(SharedShape::capsule_z(*half, *radius)),
                [0.0; 3],
                half + radius,
            ),
            Solid::HalfSpace { .. } => (None, [0.0; 3], f64::INFINITY),
            Solid::Shape(s) => {
                let b = s.compute_local_bounding_sphere();
                let c = b.center();
                (Some(s.clone()), [c.x, c.y, c.z], b.radius())
            }
        };
        let local_box = match &solid {
            Solid::Sphere { radius } => Some(([0.0; 3], [*radius; 3])),
            Solid::Capsule { half, radius } => Some(([0.0; 3], [*radius, *radius, half + radius])),
            Solid::HalfSpace { .. } => None,
            Solid::Shape(s) => {
                let b = s.compute_local_aabb();
                let (lo, hi) = (b.mins, b.maxs);
                let c = [
                    (lo.x + hi.x) / 2.0,
                    (lo.y + hi.y) / 2.0,
                    (lo.z + hi.z) / 2.0,
                ];
                let h = [
                    (hi.x - lo.x) / 2.0,
                    (hi.y - lo.y) / 2.0,
                    (hi.z - lo.z) / 2.0,
                ];
                Some((c, h))
            }
        };
        Placed {
            solid,
            parry,
            center,
            bound,
            local_box,
        }
    }

    /// The smallest `n · x` over the solid placed at `at` (`n` a unit world
    /// direction).
    fn lowest(&self, at: &Pose, n: &[f64; 3]) -> f64 {
        let c = at.apply(&self.center);
        match &self.solid {
            Solid::Sphere { radius } => dot(n, &c) - radius,
            Solid::Capsule { half, radius } => {
                let (a, b) = segment(at, *half);
                dot(n, &a).min(dot(n, &b)) - radius
            }
            Solid::HalfSpace { .. } => f64::NEG_INFINITY,
            Solid::Shape(s) => {
                let local = at.rotate_inv(n);
                let dir = Vector::new(-local[0], -local[1], -local[2]);
                if let Some(m) = s.as_support_map() {
                    let p = m.local_support_point(dir);
                    return dot(n, &at.apply(&[p.x, p.y, p.z]));
                }
                let verts: &[Vector] = match (s.as_trimesh(), s.as_compound()) {
                    (Some(t), _) => t.vertices(),
                    _ => &[],
                };
                let low = verts
                    .iter()
                    .map(|p| dot(n, &at.apply(&[p.x, p.y, p.z])))
                    .fold(f64::INFINITY, f64::min);
                if let Some(c) = s.as_compound() {
                    return c
                        .shapes()
                        .iter()
                        .map(|(p, sh)| {
                            let b = sh.compute_local_bounding_sphere();
                            let q = p.transform_point(b.center());
                            dot(n, &at.apply(&[q.x, q.y, q.z])) - b.radius()
                        })
                        .fold(low, f64::min);
                }
                low
            }
        }
    }
}

/// The world end points of a capsule's segment placed at `at`.
#[inline]
fn segment(at: &Pose, half: f64) -> ([f64; 3], [f64; 3]) {
    (at.apply(&[0.0, 0.0, -half]), at.apply(&[0.0, 0.0, half]))
}

/// The segment and radius of a sphere or capsule placed at `at`; `None` for the
/// other solids.
#[inline]
fn swept(p: &Placed, at: &Pose) -> Option<([f64; 3], [f64; 3], f64)> {
    match p.solid {
        Solid::Sphere { radius } => Some((at.translation, at.translation, radius)),
        Solid::Capsule { half, radius } => {
            let (a, b) = segment(at, half);
            Some((a, b, radius))
        }
        _ => None,
    }
}

fn sub(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// The distance between segments `p1 q1` and `p2 q2` (either may be a point):
/// Ericson (2005), §5.1.9, `ClosestPtSegmentSegment`.
pub fn segment_distance(p1: &[f64; 3], q1: &[f64; 3], p2: &[f64; 3], q2: &[f64; 3]) -> f64 {
    const EPS: f64 = 1e-300;
    let (d1, d2, r) = (sub(q1, p1), sub(q2, p2), sub(p1, p2));
    let (a, e, f) = (dot(&d1, &d1), dot(&d2, &d2), dot(&d2, &r));
    let (s, t) = if a <= EPS && e <= EPS {
        (0.0, 0.0)
    } else if a <= EPS {
        (0.0, (f / e).clamp(0.0, 1.0))
    } else {
        let c = dot(&d1, &r);
        if e <= EPS {
            ((-c / a).clamp(0.0, 1.0), 0.0)
        } else {
            let b = dot(&d1, &d2);
            let denom = a * e - b * b;
            let mut s = if denom > 0.0 {
                ((b * f - c * e) / denom).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let mut t = (b * s + f) / e;
            if t < 0.0 {
                t = 0.0;
                s = (-c / a).clamp(0.0, 1.0);
            } else if t > 1.0 {
                t = 1.0;
                s = ((b - c) / a).clamp(0.0, 1.0);
            }
            (s, t)
        }
    };
    let c1 = [p1[0] + d1[0] * s, p1[1] + d1[1] * s, p1[2] + d1[2] * s];
    let c2 = [p2[0] + d2[0] * t, p2[1] + d2[1] * t, p2[2] + d2[2] * t];
    let d = sub(&c1, &c2);
    dot(&d, &d).sqrt()
}

/// Whether the bounding spheres of `a` at `pa` and `b` at `pb` are apart (the
/// pair then cannot touch).
#[inline]
pub(crate) fn apart(a: &Placed, ca: &[f64; 3], b: &Placed, cb: &[f64; 3]) -> bool {
    if let Solid::HalfSpace { normal, offset } = &a.solid {
        return dot(normal, cb) - b.bound > *offset;
    }
    if let Solid::HalfSpace { normal, offset } = &b.solid {
        return dot(normal, ca) - a.bound > *offset;
    }
    let d = sub(ca, cb);
    let r = a.bound + b.bound;
    dot(&d, &d) > r * r
}

/// Whether the box of solid `a` at `pa` ([`Placed::local_box`]) lies wholly
/// above the plane of half-space `h` (`n · x > offset` at its lowest corner):
/// then `a` does not touch `h`, without the lowest point of `a` itself (a scan
/// of a hull's vertices). False unless `h` is a half-space and `a` has a box.
#[inline]
fn box_above_plane(a: &Placed, pa: &Pose, h: &Placed) -> bool {
    let (Solid::HalfSpace { normal, offset }, Some((c, e))) = (&h.solid, &a.local_box) else {
        return false;
    };
    let reach = e[0] * dot(normal, &pa.x).abs()
        + e[1] * dot(normal, &pa.y).abs()
        + e[2] * dot(normal, &pa.z).abs();
    dot(normal, &pa.apply(c)) - reach > *offset + 1e-9 * a.bound
}

/// Whether the boxes of `a` at `pa` and `b` at `pb` ([`Placed::local_box`])
/// are apart by more than a relative `1e-9` of their size along one of the 15
/// axes of the separating-axis test (Gottschalk, Lin & Manocha, "OBBTree",
/// SIGGRAPH 1996; Ericson 2005, §4.4.1 `TestOBBOBB`, with its `1e-12` guard
/// for parallel edges): the solids inside them then cannot touch. False
/// without two boxes.
pub(crate) fn boxes_apart(a: &Placed, pa: &Pose, b: &Placed, pb: &Pose) -> bool {
    let (Some((ca, ea)), Some((cb, eb))) = (&a.local_box, &b.local_box) else {
        return false;
    };
    let margin = 1e-9 * (a.bound + b.bound);
    let (ua, ub) = ([pa.x, pa.y, pa.z], [pb.x, pb.y, pb.z]);
    // b's axes in a's frame, and |.| guarded
    let mut r = [[0.0; 3]; 3];
    let mut abs_r = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            r[i][j] = dot(&ua[i], &ub[j]);
            abs_r[i][j] = r[i][j].abs() + 1e-12;
        }
    }
    let d = sub(&pb.apply(cb), &pa.apply(ca));
    let t = [dot(&ua[0], &d), dot(&ua[1], &d), dot(&ua[2], &d)];
    for i in 0..3 {
        let rb = eb[0] * abs_r[i][0] + eb[1] * abs_r[i][1] + eb[2] * abs_r[i][2];
        if t[i].abs() > ea[i] + rb + margin {
            return true;
        }
    }
    for j in 0..3 {
        let ra = ea[0] * abs_r[0][j] + ea[1] * abs_r[1][j] + ea[2] * abs_r[2][j];
        let tj = t[0] * r[0][j] + t[1] * r[1][j] + t[2] * r[2][j];
        if tj.abs() > ra + eb[j] + margin {
            return true;
        }
    }
    // a_i × b_j (not unit vectors: |a_i × b_j| <= 1 keeps the margin a bound)
    for i in 0..3 {
        let (i1, i2) = ((i + 1) % 3, (i + 2) % 3);
        for j in 0..3 {
            let (j1, j2) = ((j + 1) % 3, (j + 2) % 3);
            let ra = ea[i1] * abs_r[i2][j] + ea[i2] * abs_r[i1][j];
            let rb = eb[j1] * abs_r[i][j2] + eb[j2] * abs_r[i][j1];
            let tt = t[i2] * r[i1][j] - t[i1] * r[i2][j];
            if tt.abs() > ra + rb + margin {
                return true;
            }
        }
    }
    false
}

/// The world centre of `p`'s bounding sphere when placed at `at`.
#[inline]
pub(crate) fn world_center(p: &Placed, at: &Pose) -> [f64; 3] {
    at.apply(&p.center)
}

/// The signed distance of `a` at `pa` and `b` at `pb` in closed form, when the
/// pair has one (spheres, capsules, half-spaces); a half-space's pose is the
/// identity (its plane is in world coordinates).
#[inline]
fn closed_form(a: &Placed, pa: &Pose, b: &Placed, pb: &Pose) -> Option<f64> {
    if let Solid::HalfSpace { normal, offset } = &a.solid {
        return Some(b.lowest(pb, normal) - offset);
    }
    if let Solid::HalfSpace { normal, offset } = &b.solid {
        return Some(a.lowest(pa, normal) - offset);
    }
    let (a1, a2, ra) = swept(a, pa)?;
    let (b1, b2, rb) = swept(b, pb)?;
    Some(segment_distance(&a1, &a2, &b1, &b2) - ra - rb)
}

/// The distance from the segment `p q` (either end may equal the other) to the
/// box `|x_i| <= h_i`, all in the box's frame; 0 when they meet.
///
/// `d²(t) = Σ_i e_i(t)²` with `e_i(t) = max(0, |p_i + t d_i| − h_i)` and
/// `d = q − p` is convex and, between the parameters where some
/// `|p_i + t d_i| = h_i` (at most six in `(0, 1)`), a quadratic whose outside
/// axes stay the same: each piece's minimiser is found exactly and the least
/// value over the pieces is the distance.
pub fn segment_box_distance(p: &[f64; 3], q: &[f64; 3], h: &[f64; 3]) -> f64 {
    let d = sub(q, p);
    let mut ts = [0.0; 8];
    ts[1] = 1.0;
    let mut k = 2;
    for i in 0..3 {
        if d[i] != 0.0 {
            for side in [-h[i], h[i]] {
                let t = (side - p[i]) / d[i];
                if t > 0.0 && t < 1.0 {
                    ts[k] = t;
                    k += 1;
                }
            }
        }
    }
    let ts = &mut ts[..k];
    ts.sort_unstable_by(f64::total_cmp);
    let gap2 = |t: f64| {
        (0..3)
            .map(|i| {
                let e = ((p[i] + t * d[i]).abs() - h[i]).max(0.0);
                e * e
            })
            .sum::<f64>()
    };
    let mut best = gap2(0.0).min(gap2(1.0));
    for w in ts.windows(2) {
        let (a, b) = (w[0], w[1]);
        let m = 0.5 * (a + b);
        // on this piece axis i is outside on the side of its sign at m:
        // e_i = s_i (p_i + t d_i) − h_i, and Σ e_i² is least at t = −Σ c_i e_i / Σ e_i²
        let (mut num, mut den, mut outside) = (0.0, 0.0, false);
        for i in 0..3 {
            let x = p[i] + m * d[i];
            if x.abs() > h[i] {
                let s = x.signum();
                num -= (s * p[i] - h[i]) * (s * d[i]);
                den += d[i] * d[i];
                outside = true;
            }
        }
        if !outside {
            // the segment is inside the box on this piece
            return 0.0;
        }
        let t = if den > 0.0 {
            (num / den).clamp(a, b)
        } else {
            m
        };
        best = best.min(gap2(t));
    }
    best.sqrt()
}

/// The half sides of a box solid (parry's cuboid), `None` for other solids.
#[inline]
fn box_half(p: &Placed) -> Option<[f64; 3]> {
    match &p.solid {
        Solid::Shape(s) => s.as_cuboid().map(|c| {
            let h = c.half_extents;
            [h.x, h.y, h.z]
        }),
        _ => None,
    }
}

/// Whether sphere or capsule `a` at `pa` touches box `b` at `pb` (closed form,
/// [`segment_box_distance`]); `None` for other pairs.
#[inline]
fn swept_box_hit(a: &Placed, pa: &Pose, b: &Placed, pb: &Pose) -> Option<bool> {
    let h = box_half(b)?;
    let (a1, a2, r) = swept(a, pa)?;
    let local = |x: &[f64; 3]| pb.rotate_inv(&sub(x, &pb.translation));
    Some(segment_box_distance(&local(&a1), &local(&a2), &h) <= r)
}

/// Whether `a` at `pa` and `b` at `pb` overlap or touch.
pub(crate) fn intersects(a: &Placed, pa: &Pose, b: &Placed, pb: &Pose) -> bool {
    intersects_at(a, pa, || to_parry(pa), b, pb, || to_parry(pb))
}

/// [`intersects`] with the poses also as parry's (`qa()`, `qb()`: asked for
/// only when parry answers, so a caller can convert each pose once).
pub(crate) fn intersects_at(
    a: &Placed,
    pa: &Pose,
    qa: impl Fn() -> PPose,
    b: &Placed,
    pb: &Pose,
    qb: impl Fn() -> PPose,
) -> bool {
    if box_above_plane(a, pa, b) || box_above_plane(b, pb, a) {
        return false;
    }
    if let Some(d) = closed_form(a, pa, b, pb) {
        return d <= 0.0;
    }
    if let Some(hit) = swept_box_hit(a, pa, b, pb).or_else(|| swept_box_hit(b, pb, a, pa)) {
        return hit;
    }
    let (Some(sa), Some(sb)) = (&a.parry, &b.parry) else {
        return false;
    };
    if boxes_apart(a, pa, b, pb) {
        return false;
    }
    // every pair of the shapes built here is supported; `true` is the safe side
    query::intersection_test(&qa(), sa.as_ref(), &qb(), sb.as_ref())
        .map_or(true, |r| r.intersecting)
}

/// The signed distance of `a` at `pa` and `b` at `pb`: the gap when apart, minus
/// the penetration depth when they overlap (convex solids; 0 for an overlap
/// involving a mesh used as given, whose depth parry does not define).
pub(crate) fn signed_distance(a: &Placed, pa: &Pose, b: &Placed, pb: &Pose) -> f64 {
    if let Some(d) = closed_form(a, pa, b, pb) {
        return d;
    }
    let (Some(sa), Some(sb)) = (&a.parry, &b.parry) else {
        return f64::INFINITY;
    };
    let (qa, qb) = (to_parry(pa), to_parry(pb));
    let d = query::distance(&qa, sa.as_ref(), &qb, sb.as_ref()).map_or(0.0, |r| r.distance);
    if d > 0.0 {
        return d;
    }
    match query::contact(&qa, sa.as_ref(), &qb, sb.as_ref(), 0.0) {
        Ok(Some(c)) => c.dist.min(0.0),
        _ => 0.0,
    }
}
