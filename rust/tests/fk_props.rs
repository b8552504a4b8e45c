//! FK, frames and Jacobian of the core against a naive 4×4 product reference.

use arm5dof::{Chain, Convention, DhRow, Error, Joint, JointKind, Pose};
use nalgebra::{Matrix4, Rotation3, Unit, Vector3};
use proptest::prelude::*;

fn rz(t: f64) -> Matrix4<f64> {
    let (s, c) = t.sin_cos();
    Matrix4::new(c, -s, 0., 0., s, c, 0., 0., 0., 0., 1., 0., 0., 0., 0., 1.)
}
fn rx(t: f64) -> Matrix4<f64> {
    let (s, c) = t.sin_cos();
    Matrix4::new(1., 0., 0., 0., 0., c, -s, 0., 0., s, c, 0., 0., 0., 0., 1.)
}
fn tr(x: f64, z: f64) -> Matrix4<f64> {
    let mut m = Matrix4::identity();
    m[(0, 3)] = x;
    m[(2, 3)] = z;
    m
}

fn pose_matrix(p: &Pose) -> Matrix4<f64> {
    p.to_matrix()
}

/// Every frame by plain 4×4 products: `base · A_1 ⋯ A_i`, the last one times
/// `tip · tool`. General joints: `origin · Rot(axis, q)` or `origin · Trans(axis q)`.
fn reference(chain: &Chain, q: &[f64]) -> Vec<Matrix4<f64>> {
    let mut out = vec![pose_matrix(&chain.base())];
    let n = chain.dof();
    for i in 0..n {
        let qi = q[i];
        let a = if let Some(rows) = chain.dh_rows() {
            let r = rows[i];
            let (theta, d) = match r.kind {
                JointKind::Revolute => (r.theta + qi, r.d),
                JointKind::Prismatic => (r.theta, r.d + qi),
            };
            match chain.convention() {
                Convention::Standard => rz(theta) * tr(0.0, d) * tr(r.a, 0.0) * rx(r.alpha),
                Convention::Modified => rx(r.alpha) * tr(r.a, 0.0) * rz(theta) * tr(0.0, d),
            }
        } else {
            let j = chain.joints().unwrap()[i];
            let u = Vector3::from(j.axis).normalize();
            let motion = match j.kind {
                JointKind::Revolute => {
                    Rotation3::from_axis_angle(&Unit::new_unchecked(u), qi).to_homogeneous()
                }
                JointKind::Prismatic => Matrix4::new_translation(&(u * qi)),
            };
            pose_matrix(&j.origin) * motion
        };
        let next = out[out.len() - 1] * a;
        out.push(next);
    }
    out[n] = out[n] * pose_matrix(&chain.tip()) * pose_matrix(&chain.tool());
    out
}

fn chain_strategy() -> impl Strategy<Value = (Chain, Vec<f64>)> {
    (1usize..9, any::<bool>()).prop_flat_map(|(n, modified)| {
        let row = (
            any::<bool>(),
            -3.2f64..3.2,
            -20.0f64..20.0,
            0.0f64..50.0,
            -3.2f64..3.2,
        );
        (
            proptest::collection::vec(row, n),
            proptest::collection::vec(-3.0f64..3.0, n),
            Just(modified),
        )
            .prop_map(|(rows, q, modified)| {
                let rows: Vec<DhRow> = rows
                    .into_iter()
                    .map(|(rev, theta, d, a, alpha)| DhRow {
                        kind: if rev {
                            JointKind::Revolute
                        } else {
                            JointKind::Prismatic
                        },
                        theta,
                        d,
                        a,
                        alpha,
                    })
                    .collect();
                let n = rows.len();
                let conv = if modified {
                    Convention::Modified
                } else {
                    Convention::Standard
                };
                let chain = Chain::new(rows, vec![-4.0; n], vec![4.0; n], conv).unwrap();
                (chain, q)
            })
    })
}

fn pose_strategy(scale: f64) -> impl Strategy<Value = Pose> {
    (
        proptest::array::uniform3(-scale..scale),
        proptest::array::uniform3(-3.2f64..3.2),
    )
        .prop_map(|(xyz, rpy)| Pose::from_xyz_rpy(xyz, rpy))
}

fn axis_strategy() -> impl Strategy<Value = [f64; 3]> {
    prop_oneof![
        Just([0.0, 0.0, 1.0]),
        Just([0.0, 0.0, -1.0]),
        Just([1.0, 0.0, 0.0]),
        Just([-1.0, 0.0, 0.0]),
        Just([0.0, 1.0, 0.0]),
        Just([0.0, -1.0, 0.0]),
        proptest::array::uniform3(-2.0f64..2.0).prop_filter("non-zero", |a| a
            .iter()
            .map(|x| x * x)
            .sum::<f64>()
            > 1e-3),
    ]
}

fn general_strategy() -> impl Strategy<Value = (Chain, Vec<f64>)> {
    (1usize..9).prop_flat_map(|n| {
        let joint = (any::<bool>(), pose_strategy(2.0), axis_strategy());
        (
            proptest::collection::vec(joint, n),
            pose_strategy(1.0),
            proptest::collection::vec(-3.0f64..3.0, n),
        )
            .prop_map(|(joints, tip, q)| {
                let joints: Vec<Joint> = joints
                    .into_iter()
                    .map(|(rev, origin, axis)| Joint {
                        kind: if rev {
                            JointKind::Revolute
                        } else {
                            JointKind::Prismatic
                        },
                        origin,
                        axis,
                    })
                    .collect();
                let n = joints.len();
                let chain = Chain::general(joints, tip, vec![-4.0; n], vec![4.0; n]).unwrap();
                (chain, q)
            })
    })
}

/// DH or general chains, with or without a base and a tool.
fn any_chain() -> impl Strategy<Value = (Chain, Vec<f64>)> {
    (
        prop_oneof![chain_strategy(), general_strategy()],
        proptest::option::of(pose_strategy(3.0)),
        proptest::option::of(pose_strategy(1.0)),
    )
        .prop_map(|((mut chain, q), base, tool)| {
            if let Some(b) = base {
                chain = chain.with_base(b).unwrap();
            }
            if let Some(t) = tool {
                chain = chain.with_tool(t).unwrap();
            }
            (chain, q)
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, rng_seed: proptest::test_runner::RngSeed::Fixed(42), ..ProptestConfig::default() })]

    #[test]
    fn fk_and_frames_match_reference((chain, q) in any_chain()) {
        let refs = reference(&chain, &q);
        let frames = chain.fk_frames(&q).unwrap();
        prop_assert_eq!(frames.len(), refs.len());
        for (f, r) in frames.iter().zip(&refs) {
            prop_assert!((f.to_matrix() - r).abs().max() < 1e-9, "{:?} {}", f, r);
        }
        let t = chain.fk(&q).unwrap();
        prop_assert_eq!(t, frames[chain.dof()]);
        let p = chain.position(&q).unwrap();
        for (pk, tk) in p.iter().zip(&t.translation) {
            prop_assert!((pk - tk).abs() < 1e-10);
        }
    }

    #[test]
    fn jacobian_matches_finite_differences((chain, q) in any_chain()) {
        let n = chain.dof();
        let j = chain.jacobian(&q).unwrap();
        let h = 1e-6;
        let r0 = chain.fk(&q).unwrap().rotation();
        for i in 0..n {
            let mut qp = q.clone();
            let mut qm = q.clone();
            qp[i] += h;
            qm[i] -= h;
            let (tp, tm) = (chain.fk(&qp).unwrap(), chain.fk(&qm).unwrap());
            for k in 0..3 {
                let fd = (tp.translation[k] - tm.translation[k]) / (2.0 * h);
                prop_assert!((j[k * n + i] - fd).abs() < 1e-5 * (1.0 + fd.abs()));
            }
            let w = (tp.rotation() - tm.rotation()) / (2.0 * h) * r0.transpose();
            let omega = [w[(2, 1)], w[(0, 2)], w[(1, 0)]];
            for k in 0..3 {
                prop_assert!((j[(k + 3) * n + i] - omega[k]).abs() < 1e-6);
            }
        }
    }

    #[test]
    fn batch_equals_single((chain, q) in any_chain()) {
        let n = chain.dof();
        let rows = 700; // above the parallel threshold
        let qs: Vec<f64> = (0..rows).flat_map(|k| q.iter().map(move |x| x + k as f64 * 1e-3)).collect();
        let mut out = vec![0.0; rows * 16];
        chain.fk_batch(&qs, &mut out);
        let mut pos = vec![0.0; rows * 3];
        chain.position_batch(&qs, &mut pos);
        let mut frames = vec![0.0; rows * 16 * (n + 1)];
        chain.frames_batch(&qs, &mut frames);
        let mut jac = vec![0.0; rows * 6 * n];
        chain.jacobian_batch(&qs, &mut jac);
        for k in (0..rows).step_by(37) {
            let qk = &qs[k * n..(k + 1) * n];
            let mut single = [0.0; 16];
            chain.fk_unchecked(qk).write_row_major(&mut single);
            prop_assert_eq!(&out[k * 16..(k + 1) * 16], &single[..]);
            prop_assert_eq!(&pos[k * 3..(k + 1) * 3], &chain.position_unchecked(qk)[..]);
            let fr = chain.fk_frames(qk).unwrap();
            for (i, f) in fr.iter().enumerate() {
                let mut m = [0.0; 16];
                f.write_row_major(&mut m);
                let at = 16 * ((n + 1) * k + i);
                prop_assert_eq!(&frames[at..at + 16], &m[..]);
            }
            prop_assert_eq!(&jac[6 * n * k..6 * n * (k + 1)], &chain.jacobian(qk).unwrap()[..]);
        }
    }
}

#[test]
fn paper_arm_at_zero() {
    let arm = Chain::paper_arm();
    let t = arm.fk(&[0.0; 5]).unwrap();
    assert_eq!(t.translation, [0.0, 0.0, 18.0]);
    assert_eq!(t.x, [0.0, 0.0, 1.0]);
    assert_eq!(t.y, [0.0, -1.0, 0.0]);
    assert_eq!(t.z, [1.0, 0.0, 0.0]);
    assert_eq!(arm.kinds(), "RPRRR");
}

#[test]
fn invalid_chains_are_errors() {
    let r = DhRow {
        kind: JointKind::Revolute,
        theta: 0.0,
        d: 0.0,
        a: 1.0,
        alpha: 0.0,
    };
    assert_eq!(
        Chain::new(vec![], vec![], vec![], Convention::Standard),
        Err(Error::NoJoints)
    );
    let nan = DhRow { a: f64::NAN, ..r };
    assert!(matches!(
        Chain::new(vec![nan], vec![0.0], vec![1.0], Convention::Standard),
        Err(Error::NonFiniteRow {
            row: 0,
            field: "a",
            ..
        })
    ));
    assert!(matches!(
        Chain::new(vec![r], vec![1.0], vec![0.0], Convention::Standard),
        Err(Error::LimitOrder { joint: 0, .. })
    ));
    assert!(matches!(
        Chain::new(vec![r], vec![0.0, 1.0], vec![1.0], Convention::Standard),
        Err(Error::LimitLength { name: "lower", .. })
    ));
    for (lo, hi) in [
        (f64::INFINITY, f64::INFINITY),
        (f64::NEG_INFINITY, f64::NEG_INFINITY),
    ] {
        assert!(matches!(
            Chain::new(vec![r], vec![lo], vec![hi], Convention::Standard),
            Err(Error::EmptyLimits { joint: 0, .. })
        ));
    }
    assert!(JointKind::parse("Q", 3).is_err());
    let j = Joint {
        kind: JointKind::Revolute,
        origin: Pose::IDENTITY,
        axis: [0.0; 3],
    };
    assert!(matches!(
        Chain::general(vec![j], Pose::IDENTITY, vec![0.0], vec![1.0]),
        Err(Error::BadTransform { .. })
    ));
    let mut skew = Pose::IDENTITY;
    skew.x[1] = 0.1;
    let j = Joint {
        axis: [0.0, 0.0, 1.0],
        origin: skew,
        ..j
    };
    assert!(Chain::general(vec![j], Pose::IDENTITY, vec![0.0], vec![1.0]).is_err());
    assert!(arm_with_bad_tool().is_err());
    let arm = Chain::paper_arm();
    assert!(matches!(
        arm.fk(&[0.0; 4]),
        Err(Error::ConfigLength {
            expected: 5,
            got: 4,
            ..
        })
    ));
    assert!(matches!(
        arm.fk(&[0.0, f64::NAN, 0.0, 0.0, 0.0]),
        Err(Error::NonFinite { index: 1, .. })
    ));
    assert!(matches!(
        arm.check_batch(
            &[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, f64::INFINITY, 0.0, 0.0],
            "q"
        ),
        Err(Error::NonFiniteBatch { row: 1, col: 2, .. })
    ));
}

fn arm_with_bad_tool() -> Result<Chain, Error> {
    let mut t = Pose::IDENTITY;
    t.translation[0] = f64::NAN;
    Chain::paper_arm().with_tool(t)
}

/// A DH chain and the same chain written as general joints give the same tool
/// pose (standard DH `Rz Tz Tx Rx` = joint about z, then the constant `Tz Tx Rx`).
#[test]
fn dh_as_general_joints() {
    let arm = Chain::paper_arm();
    let rows = arm.dh_rows().unwrap();
    let mut joints = Vec::new();
    let mut prev = Pose::IDENTITY;
    for r in rows {
        joints.push(Joint {
            kind: r.kind,
            origin: prev,
            axis: [0.0, 0.0, 1.0],
        });
        let rz = Pose::from_xyz_rpy([0.0; 3], [0.0, 0.0, r.theta]);
        let rest = Pose::from_xyz_rpy([r.a, 0.0, r.d], [r.alpha, 0.0, 0.0]);
        prev = rz.compose(&rest);
    }
    let g = Chain::general(joints, prev, arm.lower().to_vec(), arm.upper().to_vec()).unwrap();
    for q in [[0.0; 5], [0.3, 50.0, 0.4, 0.2, 0.1]] {
        let (a, b) = (arm.fk(&q).unwrap(), g.fk(&q).unwrap());
        assert!((a.to_matrix() - b.to_matrix()).abs().max() < 1e-12);
    }
    assert_eq!(g.reach_bound(), arm.reach_bound());
}
