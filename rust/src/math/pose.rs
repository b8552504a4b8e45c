//! The pose and vector math shared by forward kinematics, the Jacobian, workspace
//! grids, reachability maps and IK: one place for each formula.
//!
//! A [`Pose`] keeps its rotation as three column arrays so the per-joint kernels stay
//! plain multiply-adds on the stack (the layout the IK solver and the grid tables
//! read); conversions to nalgebra's fixed-size types are at hand for the code that
//! builds chains, where clarity matters more than the last cycle.

use super::linalg::dot;
use nalgebra::{Isometry3, Matrix3, Matrix4, Rotation3, Translation3, UnitQuaternion};
use std::ops::{Add, Mul, Neg, Sub};

/// The numbers the pose and vector formulas are written for: `f64` (one
/// configuration) and [`Lanes`] (`L` configurations at once, elementwise).
///
/// Every operation is one IEEE add, subtract, multiply or negation per lane, so a
/// formula evaluated on [`Lanes`] gives in each lane exactly what it gives on `f64`
/// (the batch kernels rely on this for bit-for-bit equality with single calls).
pub trait Real:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Neg<Output = Self>
{
    /// `v` in every lane.
    fn splat(v: f64) -> Self;
}

impl Real for f64 {
    #[inline(always)]
    fn splat(v: f64) -> f64 {
        v
    }
}

/// `L` values operated on elementwise: structure-of-arrays state of `L`
/// configurations, which the compiler turns into packed vector arithmetic.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lanes<const L: usize>(pub [f64; L]);

impl<const L: usize> Real for Lanes<L> {
    #[inline(always)]
    fn splat(v: f64) -> Self {
        Lanes([v; L])
    }
}

impl<const L: usize> Pose<Lanes<L>> {
    /// The pose of lane `l`.
    #[inline(always)]
    pub fn lane(&self, l: usize) -> Pose {
        // no closure here: see `trig::sincos_lanes`
        let (x, y, z, t) = (&self.x, &self.y, &self.z, &self.translation);
        Pose {
            x: [x[0].0[l], x[1].0[l], x[2].0[l]],
            y: [y[0].0[l], y[1].0[l], y[2].0[l]],
            z: [z[0].0[l], z[1].0[l], z[2].0[l]],
            translation: [t[0].0[l], t[1].0[l], t[2].0[l]],
        }
    }
}

// Index loops: see `trig::sincos_lanes`.
macro_rules! lanes_op {
    ($tr:ident, $f:ident, $op:tt) => {
        impl<const L: usize> $tr for Lanes<L> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: Self) -> Self {
                let (a, b) = (self.0, o.0);
                let mut r = [0.0; L];
                for l in 0..L {
                    r[l] = a[l] $op b[l];
                }
                Lanes(r)
            }
        }
    };
}
lanes_op!(Add, add, +);
lanes_op!(Sub, sub, -);
lanes_op!(Mul, mul, *);

impl<const L: usize> Neg for Lanes<L> {
    type Output = Self;
    #[inline(always)]
    #[allow(clippy::needless_range_loop)]
    fn neg(self) -> Self {
        let mut r = self.0;
        for l in 0..L {
            r[l] = -r[l];
        }
        Lanes(r)
    }
}

/// A rigid transform: rotation columns `x`, `y`, `z` and the `translation`; each
/// number an `f64`, or [`Lanes`] for `L` transforms at once.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose<R = f64> {
    pub x: [R; 3],
    pub y: [R; 3],
    pub z: [R; 3],
    pub translation: [R; 3],
}

impl Pose {
    /// The identity transform.
    pub const IDENTITY: Pose = Pose {
        x: [1.0, 0.0, 0.0],
        y: [0.0, 1.0, 0.0],
        z: [0.0, 0.0, 1.0],
        translation: [0.0, 0.0, 0.0],
    };

    /// The homogeneous 4×4 matrix.
    pub fn to_matrix(&self) -> Matrix4<f64> {
        let mut m = Matrix4::identity();
        for r in 0..3 {
            m[(r, 0)] = self.x[r];
            m[(r, 1)] = self.y[r];
            m[(r, 2)] = self.z[r];
            m[(r, 3)] = self.translation[r];
        }
        m
    }

    /// The pose of a row-major 4×4 (or 3×4: the last row is not read) matrix.
    pub fn from_row_major(m: &[f64]) -> Pose {
        Pose {
            x: [m[0], m[4], m[8]],
            y: [m[1], m[5], m[9]],
            z: [m[2], m[6], m[10]],
            translation: [m[3], m[7], m[11]],
        }
    }

    /// The rotation part as a 3×3 matrix.
    pub fn rotation(&self) -> Matrix3<f64> {
        Matrix3::from_columns(&[self.x.into(), self.y.into(), self.z.into()])
    }

    /// The pose of a rotation matrix and a translation.
    pub fn from_parts(r: &Matrix3<f64>, t: [f64; 3]) -> Pose {
        let col = |j: usize| [r[(0, j)], r[(1, j)], r[(2, j)]];
        Pose {
            x: col(0),
            y: col(1),
            z: col(2),
            translation: t,
        }
    }

    /// `Trans(xyz) · Rz(yaw) · Ry(pitch) · Rx(roll)`: a URDF `<origin xyz rpy>`
    /// (fixed-axis roll, pitch, yaw about x, y, z; ROS REP 103).
    ///
    /// # Examples
    /// ```
    /// use arm5dof::Pose;
    /// let p = Pose::from_xyz_rpy([1.0, 2.0, 3.0], [0.0, 0.0, std::f64::consts::FRAC_PI_2]);
    /// assert!((p.apply(&[1.0, 0.0, 0.0])[1] - 3.0).abs() < 1e-15);
    /// ```
    pub fn from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Pose {
        let r = Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]);
        Pose::from_parts(r.matrix(), xyz)
    }

    /// As an nalgebra isometry (the rotation is re-orthonormalised by the quaternion).
    pub fn to_isometry(&self) -> Isometry3<f64> {
        let rot = Rotation3::from_matrix_unchecked(self.rotation());
        Isometry3::from_parts(
            Translation3::from(self.translation),
            UnitQuaternion::from_rotation_matrix(&rot),
        )
    }

    /// Writes the homogeneous matrix row-major into `out[..16]`.
    #[inline(always)]
    pub fn write_row_major(&self, out: &mut [f64]) {
        for r in 0..3 {
            out[4 * r] = self.x[r];
            out[4 * r + 1] = self.y[r];
            out[4 * r + 2] = self.z[r];
            out[4 * r + 3] = self.translation[r];
        }
        out[12] = 0.0;
        out[13] = 0.0;
        out[14] = 0.0;
        out[15] = 1.0;
    }

    /// The inverse transform `(Rᵀ, −Rᵀ t)` (the rotation is taken as orthonormal).
    pub fn inverse(&self) -> Pose {
        let t = self.rotate_inv(&self.translation);
        Pose {
            x: [self.x[0], self.y[0], self.z[0]],
            y: [self.x[1], self.y[1], self.z[1]],
            z: [self.x[2], self.y[2], self.z[2]],
            translation: [-t[0], -t[1], -t[2]],
        }
    }

    /// This pose in every lane.
    #[inline(always)]
    pub fn splat<R: Real>(&self) -> Pose<R> {
        // no closure here: see `trig::sincos_lanes`
        let (x, y, z, t) = (&self.x, &self.y, &self.z, &self.translation);
        Pose {
            x: [R::splat(x[0]), R::splat(x[1]), R::splat(x[2])],
            y: [R::splat(y[0]), R::splat(y[1]), R::splat(y[2])],
            z: [R::splat(z[0]), R::splat(z[1]), R::splat(z[2])],
            translation: [R::splat(t[0]), R::splat(t[1]), R::splat(t[2])],
        }
    }
}

impl<R: Real> Pose<R> {
    /// `R v` (a direction).
    #[inline(always)]
    pub fn rotate(&self, v: &[R; 3]) -> [R; 3] {
        let (x, y, z) = (&self.x, &self.y, &self.z);
        [
            x[0] * v[0] + y[0] * v[1] + z[0] * v[2],
            x[1] * v[0] + y[1] * v[1] + z[1] * v[2],
            x[2] * v[0] + y[2] * v[1] + z[2] * v[2],
        ]
    }

    /// `Rᵀ v`: a direction in this pose's frame.
    #[inline(always)]
    pub fn rotate_inv(&self, v: &[R; 3]) -> [R; 3] {
        [dot(&self.x, v), dot(&self.y, v), dot(&self.z, v)]
    }

    /// `R v + t` (a point).
    #[inline(always)]
    pub fn apply(&self, v: &[R; 3]) -> [R; 3] {
        let r = self.rotate(v);
        let t = &self.translation;
        [r[0] + t[0], r[1] + t[1], r[2] + t[2]]
    }

    /// The product `self · b`.
    #[inline(always)]
    pub fn compose(&self, b: &Pose<R>) -> Pose<R> {
        Pose {
            x: self.rotate(&b.x),
            y: self.rotate(&b.y),
            z: self.rotate(&b.z),
            translation: self.apply(&b.translation),
        }
    }
}

/// An axis-aligned box `(lo, hi)`; [`EMPTY_BOX`] contains nothing.
pub type Bounds = ([f64; 3], [f64; 3]);

/// The empty box, the identity of [`box_union`].
pub const EMPTY_BOX: Bounds = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);

/// The smallest box containing both boxes.
#[inline]
pub fn box_union(a: Bounds, b: Bounds) -> Bounds {
    (
        [a.0[0].min(b.0[0]), a.0[1].min(b.0[1]), a.0[2].min(b.0[2])],
        [a.1[0].max(b.1[0]), a.1[1].max(b.1[1]), a.1[2].max(b.1[2])],
    )
}

/// The smallest box containing `b` and the point `p`.
#[inline]
pub fn box_include(b: Bounds, p: &[f64; 3]) -> Bounds {
    box_union(b, (*p, *p))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::SplitMix64;

    #[test]
    fn compose_inverse_apply() {
        let a = Pose::from_xyz_rpy([0.3, -1.0, 2.0], [0.4, -0.7, 2.9]);
        let b = Pose::from_xyz_rpy([-0.1, 0.5, 0.2], [-1.2, 0.3, 0.1]);
        let ab = a.compose(&b);
        let m = a.to_matrix() * b.to_matrix();
        let v = [0.7, -0.2, 1.1];
        let w = ab.apply(&v);
        let r = m * nalgebra::Vector4::new(v[0], v[1], v[2], 1.0);
        for c in 0..3 {
            assert!((w[c] - r[c]).abs() < 1e-14);
        }
        let back = ab.compose(&ab.inverse());
        for c in 0..3 {
            assert!((back.translation[c]).abs() < 1e-14);
            assert!((back.x[c] - Pose::IDENTITY.x[c]).abs() < 1e-14);
        }
        assert_eq!(
            Pose::from_row_major(&{
                let mut o = [0.0; 16];
                a.write_row_major(&mut o);
                o
            }),
            a
        );
    }

    #[test]
    fn rpy_is_fixed_axis_xyz() {
        let (r, p, y) = (0.3, -0.4, 1.2);
        let pose = Pose::from_xyz_rpy([0.0; 3], [r, p, y]);
        let rz = Rotation3::from_axis_angle(&nalgebra::Vector3::z_axis(), y);
        let ry = Rotation3::from_axis_angle(&nalgebra::Vector3::y_axis(), p);
        let rx = Rotation3::from_axis_angle(&nalgebra::Vector3::x_axis(), r);
        let want = (rz * ry * rx).into_inner();
        assert!((pose.rotation() - want).norm() < 1e-15);
    }

    #[test]
    fn boxes_and_rng() {
        let b = box_include(box_include(EMPTY_BOX, &[1.0, -2.0, 3.0]), &[0.0, 5.0, 3.5]);
        assert_eq!(b, ([0.0, -2.0, 3.0], [1.0, 5.0, 3.5]));
        let mut g = SplitMix64(1234567);
        // Reference value of the published algorithm for seed 1234567.
        assert_eq!(g.next_u64(), 6457827717110365317);
        assert!((0.0..1.0).contains(&g.next_f64()));
    }
}
