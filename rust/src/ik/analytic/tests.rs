//! Every branch of the closed forms against FK, on the arms of the benchmark.

use super::*;
use crate::math::SplitMix64;
use crate::model::{Convention, DhRow, JointKind};
use std::f64::consts::{FRAC_PI_2 as H, PI};

fn dh(rows: &[(f64, f64, f64, f64)], lim: &[f64], conv: Convention) -> Chain {
    let rows = rows
        .iter()
        .map(|&(theta, d, a, alpha)| DhRow::new(JointKind::Revolute, theta, d, a, alpha))
        .collect();
    let lower = lim.iter().map(|v| -v).collect();
    Chain::new(rows, lower, lim.to_vec(), conv).unwrap()
}

pub(crate) fn ur5() -> Chain {
    let rows = [
        (0.0, 0.089459, 0.0, H),
        (0.0, 0.0, -0.425, 0.0),
        (0.0, 0.0, -0.39225, 0.0),
        (0.0, 0.10915, 0.0, H),
        (0.0, 0.09465, 0.0, -H),
        (0.0, 0.0823, 0.0, 0.0),
    ];
    dh(&rows, &[2.0 * PI; 6], Convention::Standard)
}

pub(crate) fn puma560() -> Chain {
    let rows = [
        (0.0, 0.0, 0.0, H),
        (0.0, 0.0, 0.4318, 0.0),
        (0.0, 0.15005, 0.0203, -H),
        (0.0, 0.4318, 0.0, H),
        (0.0, 0.0, 0.0, -H),
        (0.0, 0.0, 0.0, 0.0),
    ];
    let lim = [160.0f64, 110.0, 135.0, 266.0, 100.0, 266.0].map(f64::to_radians);
    dh(&rows, &lim, Convention::Standard)
}

fn irb140() -> Chain {
    let rows = [
        (0.0, 0.352, 0.070, -H),
        (-H, 0.0, 0.360, 0.0),
        (0.0, 0.0, 0.0, H),
        (0.0, 0.380, 0.0, -H),
        (PI, 0.0, 0.0, H),
        (0.0, 0.065, 0.0, 0.0),
    ];
    let lim = [180.0f64, 100.0, 220.0, 200.0, 120.0, 400.0].map(f64::to_radians);
    dh(&rows, &lim, Convention::Standard)
}

fn kr5() -> Chain {
    let rows = [
        (0.0, 0.4, 0.18, H),
        (0.0, 0.135, 0.6, PI),
        (0.0, 0.135, 0.12, -H),
        (0.0, 0.62, 0.0, H),
        (0.0, 0.0, 0.0, -H),
        (0.0, 0.115, 0.0, PI),
    ];
    let lim = [155.0f64, 180.0, 150.0, 350.0, 130.0, 350.0].map(f64::to_radians);
    dh(&rows, &lim, Convention::Standard)
}

pub(crate) fn iiwa() -> Chain {
    let rows = [
        (0.0, 0.36, 0.0, -H),
        (0.0, 0.0, 0.0, H),
        (0.0, 0.42, 0.0, H),
        (0.0, 0.0, 0.0, -H),
        (0.0, 0.4, 0.0, -H),
        (0.0, 0.0, 0.0, H),
        (0.0, 0.126, 0.0, 0.0),
    ];
    let lim = [170.0f64, 120.0, 170.0, 120.0, 170.0, 120.0, 175.0].map(f64::to_radians);
    dh(&rows, &lim, Convention::Standard)
}

pub(crate) fn panda() -> Chain {
    let rows = [
        (0.0, 0.333, 0.0, 0.0),
        (0.0, 0.0, 0.0, -H),
        (0.0, 0.316, 0.0, H),
        (0.0, 0.0, 0.0825, H),
        (0.0, 0.384, -0.0825, -H),
        (0.0, 0.0, 0.0, H),
        (0.0, 0.107, 0.088, H),
    ];
    let rows: Vec<DhRow> = rows
        .iter()
        .map(|&(t, d, a, al)| DhRow::new(JointKind::Revolute, t, d, a, al))
        .collect();
    let lower = vec![
        -2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973,
    ];
    let upper = vec![2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973];
    Chain::new(rows, lower, upper, Convention::Modified).unwrap()
}

fn random_q(chain: &Chain, rng: &mut SplitMix64) -> Vec<f64> {
    (0..chain.dof())
        .map(|i| {
            let (lo, hi) = (chain.lower()[i].max(-PI), chain.upper()[i].min(PI));
            lo + (hi - lo) * rng.next_f64()
        })
        .collect()
}

fn opts() -> IkOptions {
    IkOptions {
        tol: 1e-10,
        orientation_tol: 1e-10,
        ..IkOptions::default()
    }
}

fn check_all_branches(chain: &Chain, name: &str, family: &str) {
    let mut a = Analytic::detect(chain).unwrap_or_else(|| panic!("{name}: not detected"));
    assert_eq!(a.name(), family, "{name}");
    let mut rng = SplitMix64(7);
    let o = opts();
    for _ in 0..300 {
        let q = random_q(chain, &mut rng);
        let t = chain.fk_unchecked(&q);
        let all = a.all(chain, &t, &q, &o, 1, 1e-6);
        assert!(!all.is_empty(), "{name}: no branch for {q:?}");
        for b in &all {
            assert!(chain.within_limits(&b.q, 0.0));
            let f = chain.fk_unchecked(&b.q);
            let pe = (0..3)
                .map(|k| (f.translation[k] - t.translation[k]).powi(2))
                .sum::<f64>()
                .sqrt();
            assert!(pe <= 1e-10, "{name}: {pe}");
            assert!(crate::math::rotation_angle(&f, &t) <= 1e-10);
        }
        // the configuration the pose came from is among them (one turn aside)
        let found = all
            .iter()
            .any(|b| b.q.iter().zip(&q).all(|(x, y)| wrap(x - y).abs() < 1e-6));
        assert!(found, "{name}: {q:?} not among {} branches", all.len());
        // the nearest branch to the true configuration is it
        let mut out = vec![0.0; 6];
        let b = a.nearest(chain, &Task::Pose(t), &q, &o, &mut out).unwrap();
        assert!(
            out.iter().zip(&q).all(|(x, y)| (x - y).abs() < 1e-6),
            "{name}"
        );
        assert!(b.newton <= NEWTON_STEPS);
    }
}

#[test]
fn ur5_every_branch_verified() {
    check_all_branches(&ur5(), "UR5", "three_parallel_two_intersecting");
}

#[test]
fn puma_every_branch_verified() {
    check_all_branches(&puma560(), "Puma560", "spherical_two_parallel");
}

#[test]
fn irb140_every_branch_verified() {
    check_all_branches(&irb140(), "IRB140", "spherical_two_parallel");
}

#[test]
fn kr5_every_branch_verified() {
    check_all_branches(&kr5(), "KR5", "spherical_two_parallel");
}

#[test]
fn intersecting_shoulder_is_detected_and_solved() {
    // a spherical wrist with axes 1 and 2 meeting, 2 and 3 not parallel
    let rows = [
        (0.0, 0.3, 0.0, H),
        (0.0, 0.0, 0.0, H),
        (0.0, 0.4, 0.05, -H),
        (0.0, 0.0, 0.0, H),
        (0.0, 0.35, 0.0, -H),
        (0.0, 0.1, 0.0, 0.0),
    ];
    let chain = dh(&rows, &[PI; 6], Convention::Standard);
    let a = Analytic::detect(&chain).unwrap();
    assert!(
        a.name().contains("spherical_two_intersecting"),
        "{}",
        a.name()
    );
    check_all_branches(&chain, "shoulder", &a.name());
}

#[test]
fn reversed_structure_is_detected() {
    // the UR5 with base and tool swapped: three parallel axes at the tool end
    let ur = ur5();
    let kin = Kin::of(&ur).unwrap().reversed();
    let joints: Vec<crate::model::Joint> = (0..6)
        .map(|i| {
            let h = kin.h[i];
            crate::model::Joint {
                kind: JointKind::Revolute,
                origin: Pose {
                    translation: if i == 0 {
                        [kin.o[0].x, kin.o[0].y, kin.o[0].z]
                    } else {
                        let d = kin.o[i] - kin.o[i - 1];
                        [d.x, d.y, d.z]
                    },
                    ..Pose::IDENTITY
                },
                axis: [h.x, h.y, h.z],
            }
        })
        .collect();
    let last = kin.o[5];
    let tip = Pose::from_parts(
        &kin.m_rot,
        [
            kin.m_pos.x - last.x,
            kin.m_pos.y - last.y,
            kin.m_pos.z - last.z,
        ],
    );
    let chain = Chain::general(joints, tip, vec![-2.0 * PI; 6], vec![2.0 * PI; 6]).unwrap();
    check_all_branches(
        &chain,
        "reversed UR5",
        "reversed three_parallel_two_intersecting",
    );
}

#[test]
fn seven_joint_arms_lock_one_joint() {
    for (chain, name) in [(iiwa(), "iiwa"), (panda(), "Panda")] {
        let mut a = Analytic::detect(&chain).unwrap_or_else(|| panic!("{name}"));
        assert!(a.locked_joint().is_some(), "{name}");
        let mut rng = SplitMix64(11);
        let o = opts();
        for _ in 0..100 {
            let q = random_q(&chain, &mut rng);
            let t = chain.fk_unchecked(&q);
            let mut out = vec![0.0; 7];
            a.nearest(&chain, &Task::Pose(t), &q, &o, &mut out)
                .unwrap_or_else(|| panic!("{name}: {q:?}"));
            // the seed's own locked value reaches the pose: its branch comes back
            assert!(
                out.iter().zip(&q).all(|(x, y)| (x - y).abs() < 1e-6),
                "{name}"
            );
            let all = a.all(&chain, &t, &q, &o, 8, 1e-6);
            for b in &all {
                assert!(chain.within_limits(&b.q, 0.0));
                let f = chain.fk_unchecked(&b.q);
                assert!(crate::math::rotation_angle(&f, &t) <= 1e-10);
            }
        }
    }
}

#[test]
fn random_axes_are_not_decomposable() {
    let mut rng = SplitMix64(3);
    for _ in 0..50 {
        let rows: Vec<(f64, f64, f64, f64)> = (0..6)
            .map(|_| {
                (
                    rng.next_f64(),
                    0.1 + 0.3 * rng.next_f64(),
                    0.1 + 0.3 * rng.next_f64(),
                    0.2 + 1.2 * rng.next_f64(),
                )
            })
            .collect();
        let chain = dh(&rows, &[PI; 6], Convention::Standard);
        assert!(Analytic::detect(&chain).is_none());
    }
}

#[test]
fn near_decomposable_arms_fall_back() {
    // each arm with one axis or offset moved by 1e-6: not decomposable
    for base in [ur5(), puma560(), kr5()] {
        let rows = base.dh_rows().unwrap().to_vec();
        for k in 0..6 {
            for field in 0..2 {
                let mut r = rows.clone();
                if field == 0 {
                    r[k].alpha += 1e-6;
                } else {
                    r[k].a += 1e-6;
                }
                let c = Chain::new(
                    r,
                    base.lower().to_vec(),
                    base.upper().to_vec(),
                    Convention::Standard,
                )
                .unwrap();
                if let Some(mut a) = Analytic::detect(&c) {
                    // a change that keeps the structure (a length along a parallel
                    // pair) must still give verified branches only
                    let mut rng = SplitMix64(k as u64);
                    let q = random_q(&c, &mut rng);
                    let t = c.fk_unchecked(&q);
                    for b in a.all(&c, &t, &q, &opts(), 1, 1e-6) {
                        assert!(crate::math::rotation_angle(&c.fk_unchecked(&b.q), &t) <= 1e-10);
                    }
                }
            }
        }
    }
}

#[test]
fn noise_of_1e12_is_still_decomposable() {
    let rows: Vec<DhRow> = ur5()
        .dh_rows()
        .unwrap()
        .iter()
        .map(|r| DhRow {
            alpha: r.alpha + 1e-12,
            ..*r
        })
        .collect();
    let c = Chain::new(rows, vec![-PI; 6], vec![PI; 6], Convention::Standard).unwrap();
    let mut a = Analytic::detect(&c).unwrap();
    let mut rng = SplitMix64(5);
    for _ in 0..50 {
        let q = random_q(&c, &mut rng);
        let t = c.fk_unchecked(&q);
        let all = a.all(&c, &t, &q, &opts(), 1, 1e-6);
        assert!(all
            .iter()
            .any(|b| b.q.iter().zip(&q).all(|(x, y)| wrap(x - y).abs() < 1e-6)));
    }
}

#[test]
fn limits_of_two_turns_give_both_turns() {
    let chain = ur5();
    let mut a = Analytic::detect(&chain).unwrap();
    let q = [0.5, -1.0, 1.2, -0.4, 0.8, 0.3];
    let t = chain.fk_unchecked(&q);
    let all = a.all(&chain, &t, &q, &opts(), 1, 1e-6);
    // limits ±2π: every joint has two in-limit turns, so 2^6 per branch
    let same: Vec<_> = all
        .iter()
        .filter(|b| b.q.iter().zip(&q).all(|(x, y)| wrap(x - y).abs() < 1e-6))
        .collect();
    assert_eq!(same.len(), 64);
}

#[test]
fn wrist_singularity_gives_a_flagged_representative() {
    let chain = puma560();
    let mut a = Analytic::detect(&chain).unwrap();
    let q = [0.3, -0.5, 0.4, 0.7, 0.0, -0.2];
    let t = chain.fk_unchecked(&q);
    let all = a.all(&chain, &t, &q, &opts(), 1, 1e-6);
    assert!(!all.is_empty());
    assert!(all.iter().any(|b| b.singular));
    for b in &all {
        assert!(crate::math::rotation_angle(&chain.fk_unchecked(&b.q), &t) <= 1e-10);
    }
}

#[test]
fn free_roll_about_the_last_axis_keeps_the_seed_roll() {
    let chain = ur5();
    let mut a = Analytic::detect(&chain).unwrap();
    let q = [0.5, -1.0, 1.2, -0.4, 0.8, 0.3];
    let t = chain.fk_unchecked(&q);
    let o = IkOptions {
        mask: Some([1.0, 1.0, 1.0, 1.0, 1.0, 0.0]),
        mask_frame: MaskFrame::Target,
        ..opts()
    };
    let task = Task::of(&Target::Pose(t), &o).unwrap();
    assert!(a.complete(&task));
    let seed = [0.4, -0.9, 1.1, -0.3, 0.7, 2.0];
    let mut out = vec![0.0; 6];
    a.nearest(&chain, &task, &seed, &o, &mut out).unwrap();
    assert_eq!(out[5], 2.0);
    assert!(out[..5].iter().zip(&q).all(|(x, y)| (x - y).abs() < 1e-6));
}

#[test]
fn the_closed_form_is_detected_again_for_another_chain() {
    // the per-thread cache of the last chain's closed form follows the chain asked
    let ur = ur5();
    assert!(ik_method(&ur).is_some());
    assert!(ik_method(&Chain::paper_arm()).is_none());
    assert!(ik_method(&ur).is_some());
    let mut rows = ur.dh_rows().unwrap().to_vec();
    rows[1].alpha += 1e-6;
    let near = Chain::new(
        rows,
        ur.lower().to_vec(),
        ur.upper().to_vec(),
        Convention::Standard,
    )
    .unwrap();
    assert!(ik_method(&near).is_none());
    let t = Target::Pose(near.fk(&[0.4; 6]).unwrap());
    let (_, rep) = near.ik(&t, None, &IkOptions::default()).unwrap();
    assert!(rep.success && rep.method == Method::Numeric);
    let (_, rep) = ur
        .ik(
            &Target::Pose(ur.fk(&[0.4; 6]).unwrap()),
            None,
            &IkOptions::default(),
        )
        .unwrap();
    assert!(rep.success && rep.method == Method::Analytic);
}
