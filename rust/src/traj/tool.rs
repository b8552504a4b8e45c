//! Limits on the tool's motion along the path: linear speed, linear acceleration and
//! angular speed of the tool point, as TOPP-RA constraints (Pham & Pham 2018, sec.
//! VI: any constraint linear in `(s'', s'^2)` at a grid point fits the passes).
//!
//! Along the path `p(s)` (the tool point, FK of `q(s)`) and the tool's rotation, with
//! `x = s'^2` and `u = s''`:
//!
//! * tool velocity `p'(s) s'`, with `p'(s) = J_v(q) q'(s)`: `|p'| sqrt(x) <= V`, a bound
//!   on `x` at every grid point;
//! * angular velocity `w'(s) s'`, `w'(s) = J_w(q) q'(s)`: `|w'| sqrt(x) <= W`;
//! * tool acceleration `p''(s) x + p'(s) u`, with `p''(s) = d/ds (J_v(q(s)) q'(s))` (a
//!   central difference along the path): a bound on the norm of a vector linear in
//!   `(x, u)`. That vector lies in the plane of `p''` and `p'`, so the disc of radius
//!   `A` is replaced by its inscribed regular polygon of [`POLYGON`] sides in that
//!   plane (`d_k . v <= A cos(pi / POLYGON)` for unit `d_k` in it): linear, and never
//!   more than the norm bound allows (at most `1 - cos(pi / POLYGON)` below it).
//!
//! `J` is the geometric Jacobian of the chain at the tool point (`crate::kin`). The
//! limits hold at the grid points through the passes and at [`CHECKS`] points inside
//! every interval through the repair rounds and the final time stretch.

use super::{poll, Half, Interval, KnotPath, Run};
use crate::error::{Error, Result};
use crate::math::Pose;
use crate::model::Chain;
use crate::par;
use crate::watch::Watch;

/// Sides of the polygon inscribed in the acceleration disc.
pub const POLYGON: usize = 16;

/// Points per interval where the tool limits are checked after the passes (both ends
/// included): `0, len / (CHECKS - 1), ..., len`.
pub const CHECKS: usize = 3;

/// Limits on the tool point's motion; `None`: no limit.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ToolLimits {
    /// Largest linear speed of the tool point, length unit/s.
    pub speed: Option<f64>,
    /// Largest linear acceleration of the tool point, length unit/s².
    pub acceleration: Option<f64>,
    /// Largest angular speed of the tool, rad/s.
    pub angular_speed: Option<f64>,
}

/// The chain whose tool the limits are on, and the limits.
#[derive(Debug, Clone, Copy)]
pub struct Tool<'a> {
    /// The arm (its FK and Jacobian along the path).
    pub chain: &'a Chain,
    /// The limits.
    pub limits: ToolLimits,
}

impl Tool<'_> {
    /// Checks the limits (finite, positive, within the accepted magnitudes) and the
    /// chain's number of joints.
    pub(super) fn check(&self, n: usize) -> Result<()> {
        if self.chain.dof() != n {
            return Err(Error::OutOfRange {
                name: "arm",
                message: format!(
                    "the arm has {} joints, the knots have {n} columns",
                    self.chain.dof()
                ),
            });
        }
        let l = &self.limits;
        for (name, v) in [
            ("tool_speed", l.speed),
            ("tool_acceleration", l.acceleration),
            ("tool_angular_speed", l.angular_speed),
        ] {
            if let Some(v) = v {
                if !super::MAGNITUDE.contains(&v) {
                    return Err(Error::OutOfRange {
                        name,
                        message: format!("expected a positive limit in [1e-100, 1e100], got {v}"),
                    });
                }
            }
        }
        Ok(())
    }
}

/// The tool's derivatives along the path at one point, per unit `s`.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct ToolPoint {
    /// `p'(s)`.
    pub dp: [f64; 3],
    /// `p''(s)` (zero when no acceleration limit is set).
    pub ddp: [f64; 3],
    /// `w'(s)`.
    pub dw: [f64; 3],
}

fn norm(v: &[f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Scratch of one worker: the frames, the Jacobian and `q`, `q'`.
struct Scratch {
    frames: Vec<Pose>,
    jac: Vec<f64>,
    q: Vec<f64>,
    dq: Vec<f64>,
}

impl Scratch {
    fn new(n: usize) -> Self {
        Scratch {
            frames: vec![Pose::IDENTITY; n + 1],
            jac: vec![0.0; 6 * n],
            q: vec![0.0; n],
            dq: vec![0.0; n],
        }
    }

    /// `(J_v q', J_w q')` at offset `w` into segment `k` (the segment's cubic, also
    /// a little beyond its ends for the differences).
    fn twist(&mut self, chain: &Chain, path: &KnotPath, k: usize, w: f64) -> ([f64; 3], [f64; 3]) {
        let n = path.n;
        for j in 0..n {
            let t = path.taylor(k, j, w);
            self.q[j] = t[0];
            self.dq[j] = t[1];
        }
        chain.frames_into(&self.q, &mut self.frames);
        chain.jacobian_from_frames(&self.frames, &mut self.jac);
        let mut v = [0.0; 3];
        let mut a = [0.0; 3];
        for r in 0..3 {
            let row = |rr: usize| &self.jac[rr * n..(rr + 1) * n];
            v[r] = row(r).iter().zip(&self.dq).map(|(x, y)| x * y).sum();
            a[r] = row(r + 3).iter().zip(&self.dq).map(|(x, y)| x * y).sum();
        }
        (v, a)
    }

    fn point(&mut self, tool: &Tool<'_>, path: &KnotPath, k: usize, w: f64) -> ToolPoint {
        let (dp, dw) = self.twist(tool.chain, path, k, w);
        let mut ddp = [0.0; 3];
        if tool.limits.acceleration.is_some() {
            // central difference of p'(s); the step is relative to the segment
            let h = 1e-4 * (path.s[k + 1] - path.s[k]);
            let (up, _) = self.twist(tool.chain, path, k, w + h);
            let (down, _) = self.twist(tool.chain, path, k, w - h);
            for r in 0..3 {
                ddp[r] = (up[r] - down[r]) / (2.0 * h);
            }
        }
        ToolPoint { dp, ddp, dw }
    }
}

/// Tool points of every interval, `CHECKS` each (both ends from the interval's own
/// segment), in parallel, polling the watch between blocks.
pub(super) fn tool_points<E>(
    tool: &Tool<'_>,
    path: &KnotPath,
    iv: &[Interval],
    watch: &mut Watch<'_, E>,
) -> Run<Vec<ToolPoint>> {
    const BLOCK: usize = 1 << 14;
    let mut out = crate::alloc::try_filled(
        iv.len().saturating_mul(CHECKS),
        ToolPoint::default(),
        "the tool's speeds along the path",
    )?;
    let n = path.n;
    watch.grow(iv.len() as u64);
    for (b, block) in out.chunks_mut(BLOCK * CHECKS).enumerate() {
        par::for_each_chunk_mut(block, 64 * CHECKS, |start, part| {
            let mut sc = Scratch::new(n);
            for (o, slot) in part.iter_mut().enumerate() {
                let idx = b * BLOCK * CHECKS + start + o;
                let it = &iv[idx / CHECKS];
                let c = (idx % CHECKS) as f64 / (CHECKS - 1) as f64;
                *slot = sc.point(tool, path, it.k, it.w0 + c * it.len);
            }
        });
        poll(watch, block.len() / CHECKS)?;
    }
    Ok(out)
}

/// Largest `x = s'^2` the tool's speed limits allow at a point, limits scaled by `sc`.
pub(super) fn x_bound(lim: &ToolLimits, p: &ToolPoint, sc: f64) -> f64 {
    let mut x = f64::INFINITY;
    for (limit, d) in [(lim.speed, norm(&p.dp)), (lim.angular_speed, norm(&p.dw))] {
        if let (Some(l), true) = (limit, d > 0.0) {
            x = x.min((sc * l / d).powi(2));
        }
    }
    x
}

/// Unit directions in the plane of `a` and `b` (`POLYGON` of them, or `±a` when the
/// plane is a line, none when both are zero).
fn plane_directions(a: &[f64; 3], b: &[f64; 3], out: &mut Vec<[f64; 3]>) {
    out.clear();
    let (e1, base) = if norm(a) >= norm(b) { (a, b) } else { (b, a) };
    let n1 = norm(e1);
    if n1 == 0.0 {
        return;
    }
    let e1 = [e1[0] / n1, e1[1] / n1, e1[2] / n1];
    let c = dot(base, &e1);
    let r = [
        base[0] - c * e1[0],
        base[1] - c * e1[1],
        base[2] - c * e1[2],
    ];
    let n2 = norm(&r);
    if n2 <= 1e-12 * n1.max(norm(base)) {
        out.push(e1);
        out.push([-e1[0], -e1[1], -e1[2]]);
        return;
    }
    let e2 = [r[0] / n2, r[1] / n2, r[2] / n2];
    for k in 0..POLYGON {
        let th = 2.0 * std::f64::consts::PI * k as f64 / POLYGON as f64;
        let (s, co) = th.sin_cos();
        out.push([
            co * e1[0] + s * e2[0],
            co * e1[1] + s * e2[1],
            co * e1[2] + s * e2[2],
        ]);
    }
}

/// The acceleration half-planes `p x_i + r x_{i+1} <= c` of an interval of length
/// `len` from its end points `left`, `right` (limit scaled by `sc`).
pub(super) fn halves(
    lim: &ToolLimits,
    left: &ToolPoint,
    right: &ToolPoint,
    len: f64,
    sc: f64,
    dirs: &mut Vec<[f64; 3]>,
    out: &mut Vec<Half>,
) {
    let Some(a) = lim.acceleration else {
        return;
    };
    let c = sc * a * (std::f64::consts::PI / POLYGON as f64).cos();
    let inv = 1.0 / (2.0 * len);
    // left end: p'' x + p' (y - x) / (2Δ); right end: p'' y + p' (y - x) / (2Δ)
    for (pt, at_left) in [(left, true), (right, false)] {
        plane_directions(&pt.ddp, &pt.dp, dirs);
        for d in dirs.iter() {
            let (dd, dv) = (dot(d, &pt.ddp), dot(d, &pt.dp));
            let (p, r) = if at_left {
                (dd - dv * inv, dv * inv)
            } else {
                (-dv * inv, dd + dv * inv)
            };
            out.push(Half { p, r, c });
        }
    }
}

/// Ratios of the tool's speed, acceleration and angular speed to their limits at a
/// point with `x = s'^2` and `u = s''` (0 for an absent limit).
pub(super) fn ratios(lim: &ToolLimits, p: &ToolPoint, x: f64, u: f64) -> [f64; 3] {
    let sd = x.max(0.0).sqrt();
    let acc = [
        p.ddp[0] * x + p.dp[0] * u,
        p.ddp[1] * x + p.dp[1] * u,
        p.ddp[2] * x + p.dp[2] * u,
    ];
    let r = |l: Option<f64>, v: f64| l.map_or(0.0, |l| v / l);
    [
        r(lim.speed, norm(&p.dp) * sd),
        r(lim.acceleration, norm(&acc)),
        r(lim.angular_speed, norm(&p.dw) * sd),
    ]
}
