//! Tests of the solver, its batch and path entry points.
#![allow(clippy::needless_range_loop)]

use super::analytic::Method;
use super::options::{IkOptions, MaskFrame, Target};
use super::report::{IkReport, Reason};
use super::restarts::RestartDraw;
use super::solver::{poll_stride, Budget, IkSolver, MAX_ROWS};
use crate::kin::axis_column;
use crate::kin::frame_eval::FrameEval;
use crate::kin::Pose;
use crate::math::{cross, dot, SplitMix64};
use crate::math::{norm_n, spd_inverse3};
use crate::math::{rotation_angle, rotation_log};
use crate::model::{Chain, JointKind};
use crate::model::{Convention, DhRow};
use proptest::prelude::*;

fn paper_q(u: [f64; 5]) -> Vec<f64> {
    let arm = Chain::paper_arm();
    (0..5)
        .map(|i| arm.lower()[i] + u[i] * (arm.upper()[i] - arm.lower()[i]))
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, rng_seed: proptest::test_runner::RngSeed::Fixed(42), ..ProptestConfig::default() })]

    /// FK round trip on the paper arm: converged, within limits, honest error.
    #[test]
    fn paper_round_trip(u in proptest::array::uniform5(0.0f64..=1.0)) {
        let arm = Chain::paper_arm();
        let q_true = paper_q(u);
        let p = arm.position(&q_true).unwrap();
        let (q, rep) = arm.ik(&Target::Position(p), None, &IkOptions::default()).unwrap();
        prop_assert!(arm.within_limits(&q, 0.0));
        let got = arm.position(&q).unwrap();
        let err = ((got[0]-p[0]).powi(2) + (got[1]-p[1]).powi(2) + (got[2]-p[2]).powi(2)).sqrt();
        prop_assert!((err - rep.position_error).abs() <= 1e-12 * (1.0 + err));
        prop_assert!(rep.success, "{:?}", rep);
        prop_assert!(err <= 1e-9);
    }

    /// Arbitrary targets (mostly unreachable): q inside the limits, error honest.
    #[test]
    fn any_target_stays_in_limits(x in -500.0f64..500.0, y in -500.0f64..500.0, z in -500.0f64..500.0) {
        let arm = Chain::paper_arm();
        let opts = IkOptions { restarts: 3, ..IkOptions::default() };
        let (q, rep) = arm.ik(&Target::Position([x, y, z]), None, &opts).unwrap();
        prop_assert!(arm.within_limits(&q, 0.0));
        let got = arm.position(&q).unwrap();
        let err = ((got[0]-x).powi(2) + (got[1]-y).powi(2) + (got[2]-z).powi(2)).sqrt();
        prop_assert!((err - rep.position_error).abs() <= 1e-12 * (1.0 + err));
        prop_assert_eq!(rep.success, rep.position_error <= opts.tol);
    }
}

#[test]
fn prismatic_not_wrapped_and_single_joint() {
    let row = DhRow {
        kind: JointKind::Prismatic,
        theta: 0.0,
        d: 0.0,
        a: 0.0,
        alpha: 0.0,
    };
    let arm = Chain::new(vec![row], vec![0.0], vec![50.0], Convention::Standard).unwrap();
    let (q, rep) = arm
        .ik(
            &Target::Position([0.0, 0.0, 13.0]),
            None,
            &IkOptions::default(),
        )
        .unwrap();
    assert!(rep.success);
    assert!((q[0] - 13.0).abs() < 1e-9);
    // beyond the limit: stays on it; beyond the reach bound (50): proven
    let (q, rep) = arm
        .ik(
            &Target::Position([0.0, 0.0, 80.0]),
            None,
            &IkOptions::default(),
        )
        .unwrap();
    assert_eq!(q[0], 50.0);
    assert_eq!(rep.reason, Reason::Unreachable);
    let once = IkOptions {
        restarts: 0,
        ..IkOptions::default()
    };
    let (_, rep) = arm
        .ik(&Target::Position([0.0, 0.0, 80.0]), None, &once)
        .unwrap();
    assert_eq!(rep.reason, Reason::Unreachable);
    assert!((rep.position_error - 30.0).abs() < 1e-12);
}

#[test]
fn pose_target_modified_convention() {
    let arm = six_joint_chain(0.0, Convention::Modified);
    let q_true = [0.4, -0.5, 0.6, 1.0, 0.2, -1.3];
    let t = arm.fk(&q_true).unwrap();
    let (q, rep) = arm
        .ik(&Target::Pose(t), None, &IkOptions::default())
        .unwrap();
    assert!(rep.success, "{rep:?}");
    assert!(rep.orientation_error <= 1e-9 && rep.position_error <= 1e-9);
    let got = arm.fk(&q).unwrap();
    assert!(rotation_angle(&got, &t) <= 1e-9);
}

#[test]
fn batch_equals_single_and_validation() {
    let arm = Chain::paper_arm();
    let targets: Vec<Target> = (0..100)
        .map(|k| {
            let u = (k as f64 * 0.618_034).fract();
            let q = paper_q([u, 1.0 - u, 0.5 * u, u * u, 0.3]);
            Target::Position(arm.position(&q).unwrap())
        })
        .collect();
    let opts = IkOptions::default();
    let mut qs = vec![0.0; 500];
    let empty = IkReport {
        success: false,
        position_error: 0.0,
        orientation_error: 0.0,
        task_error: 0.0,
        iterations: 0,
        restarts: 0,
        reason: Reason::IterationLimit,
        method: Method::Numeric,
        singular: false,
    };
    let mut reps = vec![empty; 100];
    arm.ik_batch(&targets, None, &opts, &mut qs, &mut reps)
        .unwrap();
    for (k, t) in targets.iter().enumerate() {
        let (q, rep) = arm.ik(t, None, &opts).unwrap();
        assert_eq!(&qs[5 * k..5 * k + 5], &q[..]);
        assert_eq!(
            (
                reps[k].success,
                reps[k].iterations,
                reps[k].restarts,
                reps[k].reason
            ),
            (rep.success, rep.iterations, rep.restarts, rep.reason)
        );
        assert_eq!(reps[k].position_error, rep.position_error);
    }
    let bad = IkOptions {
        tol: 0.0,
        ..opts.clone()
    };
    assert!(arm.ik(&targets[0], None, &bad).is_err());
    let err = arm
        .ik(&targets[0], Some(&[0.0, 0.0, 0.0, 0.0, 1.0]), &opts)
        .unwrap_err();
    assert!(err
        .to_string()
        .contains("q0[4] = 1 is outside the joint limits"));
    assert!(arm
        .ik(&Target::Position([f64::NAN, 0.0, 0.0]), None, &opts)
        .is_err());
}

fn six_joint() -> Chain {
    six_joint_chain(1.1, Convention::Standard)
}

/// A 6-joint R/P test chain; `alpha0` is the first row's twist.
fn six_joint_chain(alpha0: f64, convention: Convention) -> Chain {
    let r = |kind, a: f64, alpha: f64| DhRow::new(kind, 0.3, 0.1, a, alpha);
    use JointKind::{Prismatic as P, Revolute as R};
    let rows = vec![
        r(R, 0.0, alpha0),
        r(R, 0.4, 1.2),
        r(P, 0.2, -0.7),
        r(R, 0.3, 1.5),
        r(R, 0.0, -1.1),
        r(R, 0.1, 0.9),
    ];
    let lo = vec![-3.0, -3.0, 0.0, -3.0, -3.0, -3.0];
    let hi = vec![3.0, 3.0, 1.0, 3.0, 3.0, 3.0];
    Chain::new(rows, lo, hi, convention).unwrap()
}

/// A solver reused across starts, masks, target kinds and posture solves gives
/// what a fresh solver gives, bit for bit: what it keeps of the last start
/// (`start_q`, `start_jac`) never leaks into a different problem.
#[test]
fn reused_solver_equals_fresh_solvers() {
    for arm in [Chain::paper_arm(), six_joint()] {
        let n = arm.dof();
        let mid = arm.mid();
        let other: Vec<f64> = (0..n)
            .map(|i| arm.lower()[i] + 0.3 * (arm.upper()[i] - arm.lower()[i]))
            .collect();
        let plain = IkOptions::default();
        let masked = IkOptions {
            mask: Some([1.0, 0.5, 2.0, 0.0, 0.0, 0.0]),
            ..plain.clone()
        };
        let frame = IkOptions {
            mask_frame: MaskFrame::Target,
            ..masked.clone()
        };
        let mut solver = IkSolver::new(&arm);
        for k in 0..60 {
            let u: Vec<f64> = (0..n)
                .map(|i| ((k * 7 + i * 3) % 11) as f64 / 10.0)
                .collect();
            let q: Vec<f64> = (0..n)
                .map(|i| arm.lower()[i] + u[i] * (arm.upper()[i] - arm.lower()[i]))
                .collect();
            let pose = arm.fk(&q).unwrap();
            let (target, opts) = match k % 5 {
                0 | 1 => (Target::Position(pose.translation), &plain),
                2 => (Target::Pose(pose), &masked),
                3 => (Target::Pose(pose), &frame),
                _ => (Target::Pose(pose), &plain),
            };
            let start = if k % 7 == 6 { &other } else { &mid };
            let mut q_reused = vec![0.0; n];
            let mut q_fresh = vec![0.0; n];
            let a = solver.solve(&target, start, opts, None, &mut q_reused);
            let b = IkSolver::new(&arm).solve(&target, start, opts, None, &mut q_fresh);
            assert_eq!(q_reused, q_fresh, "target {k}");
            // (Debug: round-trip float digits, and NaN equals NaN)
            assert_eq!(format!("{a:?}"), format!("{b:?}"), "target {k}");
            if k % 9 == 8 {
                // a posture solve in between (the minimal-motion sweep's)
                let mut out = vec![0.0; n];
                let mut never = || false;
                let mut budget = Budget::new(opts, n, &mut never);
                solver.nearest_solution(&target, start, &other, opts, &mut out, &mut budget);
            }
        }
    }
}

/// `spd_inverse3` against the identity `A A⁻¹ = I` on damped Gram matrices of
/// every condition the three-row step meets, and `None` for matrices that are
/// not positive definite or not finite.
#[test]
fn spd_inverse3_inverts_and_rejects() {
    let mut rng = SplitMix64(7);
    for k in 0..2000 {
        // J D⁻¹ Jᵀ + μI of a random 3 × 5 J, μ from 1e-12 to 1
        let j: Vec<f64> = (0..15).map(|_| rng.next_f64() * 2.0 - 1.0).collect();
        let mu = 10f64.powi(-(k % 13));
        let mut a = [mu, 0.0, mu, 0.0, 0.0, mu];
        let idx = [(0, 0), (1, 0), (1, 1), (2, 0), (2, 1), (2, 2)];
        for (e, &(r, c)) in idx.iter().enumerate() {
            a[e] += (0..5).map(|i| j[r * 5 + i] * j[c * 5 + i]).sum::<f64>();
        }
        let inv = spd_inverse3(&a).expect("positive definite");
        let full = |m: &[f64; 6], r: usize, c: usize| {
            let (r, c) = if r >= c { (r, c) } else { (c, r) };
            m[r * (r + 1) / 2 + c]
        };
        for r in 0..3 {
            for c in 0..3 {
                let v: f64 = (0..3).map(|t| full(&a, r, t) * full(&inv, t, c)).sum();
                let want = if r == c { 1.0 } else { 0.0 };
                assert!((v - want).abs() <= 1e-6, "{k}: {v} at ({r}, {c})");
            }
        }
    }
    let nan = f64::NAN;
    for bad in [
        [1.0, 0.0, 1.0, 0.0, 0.0, -1.0],
        [1.0, 2.0, 1.0, 0.0, 0.0, 1.0],
        [0.0, 0.0, 1.0, 0.0, 0.0, 1.0],
        [1.0, 1.0, 1.0, 1.0, 1.0, 1.0],
        [1.0, 0.0, 1.0, 0.0, 0.0, nan],
        [f64::INFINITY, 0.0, 1.0, 0.0, 0.0, 1.0],
    ] {
        assert_eq!(spd_inverse3(&bad), None, "{bad:?}");
    }
}

/// `FrameEval` gives `Chain::frames_into` bit for bit, and axes through the
/// joints' evaluation frames whose position columns match the geometric
/// Jacobian: standard and modified DH with a base and a tool, a general chain
/// (prismatic, skew axes, more than four revolute joints).
#[test]
fn frame_eval_matches_the_chain() {
    let tool = Pose::from_xyz_rpy([0.1, -0.2, 0.3], [0.4, 0.1, -0.2]);
    let base = Pose::from_xyz_rpy([1.0, 2.0, -0.5], [0.2, -0.3, 0.7]);
    let placed = |c: Chain| c.with_base(base).unwrap().with_tool(tool).unwrap();
    let j = |kind, x: f64, axis: [f64; 3]| crate::Joint {
        kind,
        origin: Pose::from_xyz_rpy([x, 0.1, 0.2], [0.3, -0.2, 0.1]),
        axis,
    };
    use JointKind::{Prismatic as P, Revolute as R};
    let general = Chain::general(
        vec![
            j(R, 0.0, [0.0, 0.0, 1.0]),
            j(P, 1.0, [0.0, 1.0, 0.0]),
            j(R, 0.5, [0.3, 0.4, 0.5]),
            j(R, 0.2, [1.0, 0.0, 0.0]),
            j(R, 0.1, [0.0, -1.0, 0.2]),
            j(R, 0.3, [0.5, 0.5, 0.0]),
        ],
        Pose::from_xyz_rpy([0.2, 0.0, 0.0], [0.1, 0.0, 0.0]),
        vec![-3.0; 6],
        vec![3.0; 6],
    )
    .unwrap();
    let arms = [
        Chain::paper_arm(),
        placed(six_joint()),
        placed(six_joint_chain(0.4, Convention::Modified)),
        placed(general),
    ];
    for arm in &arms {
        let n = arm.dof();
        let mut eval = FrameEval::new(arm);
        let mut frames = vec![Pose::IDENTITY; n + 1];
        let mut axes = vec![[[0.0; 3]; 2]; n];
        for k in 0..50 {
            let q: Vec<f64> = (0..n)
                .map(|i| ((k * 31 + i * 17) % 23) as f64 * 0.27 - 3.0)
                .collect();
            eval.frames_into(arm, &q, &mut frames);
            assert_eq!(frames, arm.fk_frames(&q).unwrap());
            let p = eval.axes_into(arm, &q, &mut axes);
            let t = arm.fk(&q).unwrap().translation;
            let jac = arm.jacobian(&q).unwrap();
            for c in 0..3 {
                assert!((p[c] - t[c]).abs() <= 1e-12, "{p:?} {t:?}");
            }
            for (i, [z, o]) in axes.iter().enumerate() {
                let (lin, _) = axis_column(arm.joint_kinds()[i], z, o, &p);
                for c in 0..3 {
                    assert!((lin[c] - jac[c * n + i]).abs() <= 1e-12, "joint {i}");
                }
            }
        }
    }
}

/// The masked residual's Jacobian (log map, `J_l⁻¹ ω`) against central
/// differences of the residual, at small, medium and near-π rotation errors.
#[test]
fn masked_jacobian_matches_finite_differences() {
    let arm = six_joint();
    let q_ref = [0.2, -0.4, 0.5, 0.9, 0.3, -1.0];
    let target = Target::Pose(arm.fk(&q_ref).unwrap());
    let mut solver = IkSolver::new(&arm);
    let mut thetas = Vec::new();
    let frames = [MaskFrame::Base, MaskFrame::Target];
    for (dq, frame) in [1e-3, 0.3, 1.0, 2.2]
        .into_iter()
        .flat_map(|dq| frames.map(|f| (dq, f)))
    {
        let opts = IkOptions {
            mask: Some([1.0, 0.5, 2.0, 1.0, 3.0, 0.7]),
            mask_frame: frame,
            ..IkOptions::default()
        };
        let q: Vec<f64> = q_ref
            .iter()
            .enumerate()
            .map(|(i, v)| if i == 2 { v + 0.1 * dq } else { v + dq })
            .collect();
        solver.q.copy_from_slice(&q);
        arm.frames_into(&q, &mut solver.frames);
        IkSolver::residual(&target, &opts, &solver.frames[6], &mut solver.r);
        solver.linearise(&target, &opts);
        let theta = rotation_angle(
            &arm.fk(&q).unwrap(),
            match &target {
                Target::Pose(p) => p,
                Target::Position(_) => unreachable!(),
            },
        );
        thetas.push(theta);
        for i in 0..6 {
            let h = 1e-6;
            let mut qp = q.clone();
            let mut qm = q.clone();
            qp[i] += h;
            qm[i] -= h;
            let mut rp = [0.0; MAX_ROWS];
            let mut rm = [0.0; MAX_ROWS];
            IkSolver::residual(&target, &opts, &arm.fk(&qp).unwrap(), &mut rp);
            IkSolver::residual(&target, &opts, &arm.fk(&qm).unwrap(), &mut rm);
            for row in 0..6 {
                let fd = (rp[row] - rm[row]) / (2.0 * h);
                let an = solver.jac[row * 6 + i];
                assert!(
                    (fd - an).abs() <= 1e-6 * (1.0 + an.abs()),
                    "{frame:?} dq {dq} row {row} joint {i}: fd {fd} analytic {an}"
                );
            }
        }
    }
    // both series branches (θ < 1e-2) and the near-π log branch were hit
    assert!(thetas.iter().any(|t| *t < 1e-2), "{thetas:?}");
    assert!(thetas.iter().any(|t| *t > 2.7), "{thetas:?}");
}

/// `rotation_log` has the angle of `rotation_angle` and rebuilds the rotation.
#[test]
fn rotation_log_round_trip() {
    let rot = |w: [f64; 3]| {
        // Rodrigues: columns of exp([w]x)
        let th = norm_n(&w);
        let a = [w[0] / th, w[1] / th, w[2] / th];
        let (s, c) = th.sin_cos();
        let col = |e: [f64; 3]| {
            let axe = cross(&a, &e);
            let ad = dot(&a, &e);
            [
                c * e[0] + s * axe[0] + (1.0 - c) * ad * a[0],
                c * e[1] + s * axe[1] + (1.0 - c) * ad * a[1],
                c * e[2] + s * axe[2] + (1.0 - c) * ad * a[2],
            ]
        };
        Pose {
            x: col([1.0, 0.0, 0.0]),
            y: col([0.0, 1.0, 0.0]),
            z: col([0.0, 0.0, 1.0]),
            translation: [0.0; 3],
        }
    };
    for w in [
        [1e-7, -2e-7, 3e-7],
        [0.3, -0.2, 0.1],
        [1.0, 2.0, -0.5],
        [0.0, 0.0, 3.1],
        [-2.0, 1.5, 1.2],
        [0.0, std::f64::consts::PI - 1e-9, 0.0],
    ] {
        let r = rot(w);
        let phi = rotation_log(&r, &Pose::IDENTITY);
        let th = norm_n(&w);
        for k in 0..3 {
            assert!(
                (phi[k] - w[k]).abs() <= 1e-9 * (1.0 + th),
                "{w:?} -> {phi:?}"
            );
        }
        assert!((norm_n(&phi) - rotation_angle(&r, &Pose::IDENTITY)).abs() <= 1e-9);
    }
}

/// A position-only mask on a pose target is the position-only problem.
#[test]
fn position_mask_equals_position_target() {
    let arm = Chain::paper_arm();
    let q_true = paper_q([0.3, 0.6, 0.2, 0.8, 0.5]);
    let t = arm.fk(&q_true).unwrap();
    let opts = IkOptions::default();
    let (qa, ra) = arm
        .ik(&Target::Position(t.translation), None, &opts)
        .unwrap();
    let masked = IkOptions {
        mask: Some([1.0, 1.0, 1.0, 0.0, 0.0, 0.0]),
        ..opts.clone()
    };
    let (qb, rb) = arm.ik(&Target::Pose(t), None, &masked).unwrap();
    assert_eq!(qa, qb);
    assert_eq!(ra.iterations, rb.iterations);
    assert_eq!(ra.position_error, rb.position_error);
    assert_eq!(ra.task_error, rb.task_error);
    // rotation axes on a position target, weights with a mask: errors
    let rot = IkOptions {
        mask: Some([1.0, 1.0, 1.0, 0.0, 0.0, 1.0]),
        ..opts.clone()
    };
    let e = arm
        .ik(&Target::Position(t.translation), None, &rot)
        .unwrap_err();
    assert!(e.to_string().contains("need a (4, 4) pose target"), "{e}");
    let both = IkOptions {
        weights: [1.0, 2.0],
        ..masked.clone()
    };
    assert!(arm.ik(&Target::Pose(t), None, &both).is_err());
}

#[test]
fn rotation_angle_matches_axis_angle() {
    let arm = Chain::paper_arm();
    let a = arm.fk(&[0.1, 10.0, 0.2, 0.3, 0.4]).unwrap();
    let mut b = a;
    // rotate b about its own z axis by 0.7 rad
    let (s, c) = 0.7f64.sin_cos();
    b.x = [
        c * a.x[0] + s * a.y[0],
        c * a.x[1] + s * a.y[1],
        c * a.x[2] + s * a.y[2],
    ];
    b.y = [
        -s * a.x[0] + c * a.y[0],
        -s * a.x[1] + c * a.y[1],
        -s * a.x[2] + c * a.y[2],
    ];
    assert!((rotation_angle(&a, &b) - 0.7).abs() < 1e-12);
    assert_eq!(rotation_angle(&a, &a), 0.0);
}

/// A cancellation check that fires ends the solve with its reason; a timeout
/// likewise; both leave q inside the limits. Huge timeouts saturate.
#[test]
fn cancelled_and_timed_out_solves() {
    let arm = Chain::paper_arm();
    let target = Target::Position([100.0, 0.0, 120.0]);
    let opts = IkOptions {
        tol: 1e-300,
        restarts: 1_000_000,
        ..IkOptions::default()
    };
    let mut calls = 0;
    let (q, rep) = arm
        .ik_with(&target, None, &opts, &mut || {
            calls += 1;
            calls > 3
        })
        .unwrap();
    assert_eq!(rep.reason, Reason::Cancelled);
    assert!(rep.restarts <= 3 && arm.within_limits(&q, 0.0));
    let timed = IkOptions {
        timeout: Some(0.02),
        ..opts.clone()
    };
    let (_, rep) = arm.ik(&target, None, &timed).unwrap();
    assert_eq!(rep.reason, Reason::Timeout);
    assert!(rep.restarts > 0 && rep.restarts < 1_000_000);
    for bad in [f64::NAN, 0.0, -1.0] {
        let bad = IkOptions {
            timeout: Some(bad),
            ..opts.clone()
        };
        assert!(arm.ik(&target, None, &bad).is_err());
    }
    // beyond what an Instant holds: no deadline, the same result as none
    let few = IkOptions {
        restarts: 3,
        ..opts.clone()
    };
    let (q_none, r_none) = arm.ik(&target, None, &few).unwrap();
    for huge in [1e19, 1e300, f64::INFINITY, f64::MAX] {
        let o = IkOptions {
            timeout: Some(huge),
            ..few.clone()
        };
        // (Debug: NaN equals NaN)
        let got = arm.ik(&target, None, &o).unwrap();
        assert_eq!(format!("{got:?}"), format!("{:?}", (&q_none, r_none)));
    }
}

/// The timeout and a cancellation are polled inside an attempt, not only
/// between restarts: a chain of 64 joints is polled every iteration, so the
/// only attempt (no restarts) stops at its first iteration.
#[test]
fn an_attempt_is_polled_between_iterations() {
    let n = 64;
    assert_eq!(poll_stride(n), 1);
    let rows = (0..n)
        .map(|k| DhRow::new(JointKind::Revolute, 0.0, 0.0, 0.1, 0.3 * (k % 3) as f64))
        .collect();
    let arm = Chain::new(rows, vec![-3.0; n], vec![3.0; n], Convention::Standard).unwrap();
    let target = Target::Position([1.0, 2.0, 0.5]);
    let opts = IkOptions {
        restarts: 0,
        ..IkOptions::default()
    };
    let mut calls = 0;
    let (q, rep) = arm
        .ik_with(&target, None, &opts, &mut || {
            calls += 1;
            true
        })
        .unwrap();
    assert_eq!(
        (rep.reason, rep.iterations, calls),
        (Reason::Cancelled, 1, 1)
    );
    assert!(arm.within_limits(&q, 0.0));
    let (_, free) = arm.ik(&target, None, &opts).unwrap();
    assert!(free.iterations > 1, "{free:?}");
}

/// The Halton restarts are the same for a seed, differ between seeds, and lie
/// inside the sampling box.
#[test]
fn restart_draws_cover_the_box_deterministically() {
    let arm = six_joint();
    let (lo, hi) = (arm.lower().to_vec(), arm.upper().to_vec());
    let draw = |seed| {
        let mut d = RestartDraw::new(seed);
        let mut out = vec![0.0; 6];
        (0..64)
            .map(|_| {
                d.next_into(&arm, &lo, &hi, 1.0, &mut out);
                out.clone()
            })
            .collect::<Vec<_>>()
    };
    let (a, b, c) = (draw(1), draw(1), draw(2));
    assert_eq!(a, b);
    assert_ne!(a, c);
    for q in &a {
        assert!(arm.within_limits(q, 0.0));
    }
    // low discrepancy: each half of joint 0's range holds 32 +- 1 of 64 points
    let below = a.iter().filter(|q| q[0] < 0.0).count();
    assert!((31..=33).contains(&below), "{below}");
}
