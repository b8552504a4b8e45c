//! FK, frames and Jacobian of the core against a naive 4×4 product reference.

use arm5dof::{Chain, Convention, DhRow, Error, JointKind};
use nalgebra::Matrix4;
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

fn reference(chain: &Chain, q: &[f64]) -> Vec<Matrix4<f64>> {
    let mut out = vec![Matrix4::identity()];
    for (r, &qi) in chain.rows().iter().zip(q) {
        let (theta, d) = match r.kind {
            JointKind::Revolute => (r.theta + qi, r.d),
            JointKind::Prismatic => (r.theta, r.d + qi),
        };
        let a = match chain.convention() {
            Convention::Standard => rz(theta) * tr(0.0, d) * tr(r.a, 0.0) * rx(r.alpha),
            Convention::Modified => rx(r.alpha) * tr(r.a, 0.0) * rz(theta) * tr(0.0, d),
        };
        let next = out[out.len() - 1] * a;
        out.push(next);
    }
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

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, rng_seed: proptest::test_runner::RngSeed::Fixed(42), ..ProptestConfig::default() })]

    #[test]
    fn fk_and_frames_match_reference((chain, q) in chain_strategy()) {
        let refs = reference(&chain, &q);
        let frames = chain.fk_frames(&q).unwrap();
        for (f, r) in frames.iter().zip(&refs) {
            prop_assert!((f.to_matrix() - r).abs().max() < 1e-9);
        }
        let t = chain.fk(&q).unwrap();
        prop_assert_eq!(t, frames[chain.dof()]);
        let p = chain.position(&q).unwrap();
        for (pk, tk) in p.iter().zip(&t.translation) {
            prop_assert!((pk - tk).abs() < 1e-10);
        }
    }

    #[test]
    fn jacobian_matches_finite_differences((chain, q) in chain_strategy()) {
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
    fn batch_equals_single((chain, q) in chain_strategy()) {
        let n = chain.dof();
        let rows = 700; // above the parallel threshold
        let qs: Vec<f64> = (0..rows).flat_map(|k| q.iter().map(move |x| x + k as f64 * 1e-3)).collect();
        let mut out = vec![0.0; rows * 16];
        chain.fk_batch(&qs, &mut out);
        let mut pos = vec![0.0; rows * 3];
        chain.position_batch(&qs, &mut pos);
        for k in (0..rows).step_by(37) {
            let qk = &qs[k * n..(k + 1) * n];
            let mut single = [0.0; 16];
            chain.fk_unchecked(qk).write_row_major(&mut single);
            prop_assert_eq!(&out[k * 16..(k + 1) * 16], &single[..]);
            prop_assert_eq!(&pos[k * 3..(k + 1) * 3], &chain.position_unchecked(qk)[..]);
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
    assert!(JointKind::parse("Q", 3).is_err());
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
