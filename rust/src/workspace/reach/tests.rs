use super::*;
use crate::error::Error;
use crate::kin::Pose;
use crate::model::Convention;
use crate::model::{Chain, JointKind};
use crate::workspace::manipulability::*;
use crate::workspace::sampling::*;
use crate::workspace::voxel::*;
use crate::workspace::Grid;

const DEG: f64 = std::f64::consts::PI / 180.0;

fn total(m: &ReachMap) -> u64 {
    match &m.counts {
        Counts::U32(c) => c.iter().map(|&x| x as u64).sum(),
        Counts::U64(c) => c.iter().sum(),
    }
}

#[test]
fn grid_map_counts_every_configuration() {
    let arm = Chain::paper_arm();
    let g = Grid::new(
        &arm,
        &[5.0 * DEG, 5.0, 5.0 * DEG, 5.0 * DEG, 5.0 * DEG],
        true,
    )
    .unwrap();
    let (lo, hi) = g.bounds_estimate();
    let frame = VoxelBox::covering(lo, hi, 7.0).unwrap();
    let mut acc = Accumulator::new(frame, true, g.count() as u64, u64::MAX).unwrap();
    let half = g.count() / 2 + 3;
    acc.add_grid(&g, 0, half);
    acc.add_grid(&g, half, g.count());
    let map = acc.finish().unwrap();
    assert_eq!(total(&map), g.count() as u64);
    assert_eq!(map.total, g.count() as u64);
    // Every grid point lies in a voxel with a count, and the best manipulability
    // there is at least that of the point.
    let mut pos = vec![0.0; 3 * g.count()];
    g.positions_into(0, &mut pos);
    let mut q = vec![0.0; 5];
    let mut frames = vec![Pose::IDENTITY; 6];
    let Counts::U32(c) = &map.counts else {
        panic!("u32 expected")
    };
    let best = map.best.as_ref().unwrap();
    let inv = 1.0 / map.frame.voxel;
    for i in (0..g.count()).step_by(97) {
        let p = [pos[3 * i], pos[3 * i + 1], pos[3 * i + 2]];
        let idx = map.frame.index(&p, inv);
        assert!(c[idx] > 0);
        g.config_into(i, &mut q);
        arm.frames_into(&q, &mut frames);
        let w = manipulability_from_frames(&arm, &frames);
        assert!(best[idx] >= w - 1e-9 * (1.0 + w));
    }
}

#[test]
fn grid_manipulability_matches_frames_any_convention() {
    // Standard and modified DH, and a general chain with tilted axes, a base
    // and a tool (the paper arm's rail would make this grid large).
    let arms = test_arms().into_iter().take(3);
    for arm in arms {
        // 0.13 rad / 0.1 over these limits: the tail is the last 3 joints.
        let g = Grid::new(&arm, &[0.25, 0.1, 0.13, 0.13, 0.13], true).unwrap();
        assert!(g.split < 4 && g.split > 0);
        let (lo, hi) = g.bounds_estimate();
        let frame = VoxelBox::covering(lo, hi, 0.25).unwrap();
        let mut acc = Accumulator::new(frame, true, g.count() as u64, u64::MAX).unwrap();
        acc.add_grid(&g, 0, g.count());
        let map = acc.finish().unwrap();
        let best = map.best.as_ref().unwrap();
        let mut want = vec![f64::NEG_INFINITY; best.len()];
        let mut q = vec![0.0; 5];
        let mut frames = vec![Pose::IDENTITY; 6];
        let inv = 1.0 / map.frame.voxel;
        for i in 0..g.count() {
            g.config_into(i, &mut q);
            arm.frames_into(&q, &mut frames);
            // Same point expression as the kernel, so the same voxel.
            let mut p = [0.0; 3];
            g.positions_into(i, &mut p);
            let idx = map.frame.index(&p, inv);
            want[idx] = want[idx].max(manipulability_from_frames(&arm, &frames));
        }
        for (b, w) in best.iter().zip(&want) {
            if w.is_finite() {
                assert!((b - w).abs() <= 1e-9 * (1.0 + w.abs()), "{b} vs {w}");
            } else {
                assert!(b.is_nan());
            }
        }
    }
}

#[test]
fn dispatched_kernel_equals_generic() {
    let arm = Chain::paper_arm();
    let g = Grid::new(
        &arm,
        &[3.0 * DEG, 3.0, 3.0 * DEG, 3.0 * DEG, 3.0 * DEG],
        true,
    )
    .unwrap();
    let (lo, hi) = g.bounds_estimate();
    // A non-power-of-two voxel, so that floors are sensitive to rounding.
    let frame = VoxelBox::covering(lo, hi, 0.7).unwrap();
    let inv = 1.0 / frame.voxel;
    let mut a = vec![0u32; frame.len()];
    let mut b = vec![0u32; frame.len()];
    let mut frames = vec![Pose::IDENTITY; g.split + 1];
    for p in (0..g.count() / g.tail_count).step_by(7) {
        g.prefix_frames(p, &mut frames);
        count_tail(&g.tail_pos, &frames[g.split], &frame, inv, &mut a);
        count_tail_generic(&g.tail_pos, &frames[g.split], &frame, inv, &mut b);
    }
    assert_eq!(a, b);
    assert!(a.iter().any(|&c| c > 0));
}

#[test]
fn flush_to_u64_keeps_totals() {
    let arm = Chain::paper_arm();
    let g = Grid::new(
        &arm,
        &[20.0 * DEG, 50.0, 20.0 * DEG, 20.0 * DEG, 20.0 * DEG],
        true,
    )
    .unwrap();
    let (lo, hi) = g.bounds_estimate();
    let frame = VoxelBox::covering(lo, hi, 20.0).unwrap();
    let map_of = |manip: bool, flush: bool| {
        // Announcing more than u32::MAX configurations allocates the totals.
        let announced = if flush { u32::MAX as u64 + 1 } else { 0 };
        let mut acc = Accumulator::new(frame, manip, announced, u64::MAX).unwrap();
        acc.add_grid(&g, 0, 10);
        if flush {
            acc.flush();
        }
        acc.add_grid(&g, 10, g.count());
        acc.finish().unwrap()
    };
    let Counts::U32(plain) = map_of(false, false).counts else {
        panic!("u32 counts expected")
    };
    let wide: Vec<u64> = plain.iter().map(|&c| c as u64).collect();
    // The counts of every layout (u32 array, counter-and-best cells, u64
    // totals) agree, and the flush keeps the best values.
    for manip in [false, true] {
        let map = map_of(manip, true);
        assert_eq!(map.counts, Counts::U64(wide.clone()));
        assert_eq!(total(&map), g.count() as u64);
        let unflushed = map_of(manip, false);
        assert_eq!(unflushed.counts, Counts::U32(plain.clone()));
        let bits = |m: &ReachMap| {
            m.best
                .as_ref()
                .map(|b| b.iter().map(|x| x.to_bits()).collect::<Vec<_>>())
        };
        assert_eq!(bits(&map), bits(&unflushed));
        assert_eq!(map.best.is_some(), manip);
    }
}

#[test]
fn samples_are_deterministic_and_bounded() {
    let arm = Chain::paper_arm();
    let (lo, hi) = sample_bounds(&arm, 7, 0, 10_000);
    let (lo2, hi2) = sample_bounds(&arm, 7, 0, 5_000);
    let (lo3, hi3) = sample_bounds(&arm, 7, 5_000, 10_000);
    for c in 0..3 {
        assert_eq!(lo[c], lo2[c].min(lo3[c]));
        assert_eq!(hi[c], hi2[c].max(hi3[c]));
    }
    let frame = VoxelBox::covering(lo, hi, 10.0).unwrap();
    let mut acc = Accumulator::new(frame, false, 10_000, u64::MAX).unwrap();
    acc.add_samples(&arm, 7, 0, 10_000);
    let map = acc.finish().unwrap();
    assert_eq!(total(&map), 10_000);
    let q = sample_config(&arm, 7, 4097);
    assert!(arm.within_limits(&q, 0.0));
}

/// Standard and modified DH chains, a general chain with tilted axes, a base
/// and a tool (5 joints each, a prismatic one among them), the paper's arm, and
/// a modified DH and a general chain whose joint 1 is the prismatic one.
fn test_arms() -> Vec<Chain> {
    use JointKind::{Prismatic as P, Revolute as R};
    let row = crate::DhRow::new;
    let rows = vec![
        row(R, 0.2, 0.1, 0.4, 0.7),
        row(P, -0.3, 0.2, 0.1, -1.2),
        row(R, 0.5, -0.1, 0.6, 1.1),
        row(R, -0.4, 0.3, 0.2, -0.6),
        row(R, 0.1, 0.0, 0.5, 0.9),
    ];
    let lo = vec![-1.0, 0.0, -1.5, -1.0, -2.0];
    let hi = vec![1.0, 0.8, 1.5, 1.0, 2.0];
    let mut arms: Vec<Chain> = [Convention::Standard, Convention::Modified]
        .iter()
        .map(|&conv| Chain::new(rows.clone(), lo.clone(), hi.clone(), conv).unwrap())
        .collect();
    let joints = rows
        .iter()
        .enumerate()
        .map(|(i, r)| crate::Joint {
            kind: r.kind,
            origin: Pose::from_xyz_rpy([r.a, r.d, 0.1 * i as f64], [r.alpha, r.theta, 0.2]),
            axis: [0.3, -0.2 * i as f64, 1.0],
        })
        .collect();
    let tip = Pose::from_xyz_rpy([0.2, 0.1, 0.0], [0.0, 0.4, 0.0]);
    arms.push(
        Chain::general(joints, tip, lo, hi)
            .unwrap()
            .with_base(Pose::from_xyz_rpy([0.5, 0.0, -0.3], [0.2, 0.1, 0.9]))
            .unwrap()
            .with_tool(Pose::from_xyz_rpy([0.0, 0.1, 0.3], [0.0, 0.0, 0.5]))
            .unwrap(),
    );
    arms.push(Chain::paper_arm());
    // Joint 1 prismatic, modified DH and general (tilted axis, base).
    let mut rows = rows;
    rows.swap(0, 1);
    let (lo, hi) = (
        vec![0.0, -1.0, -1.5, -1.0, -2.0],
        vec![0.8, 1.0, 1.5, 1.0, 2.0],
    );
    let joints: Vec<crate::Joint> = arms[2].joints().unwrap().to_vec();
    let mut joints2 = joints.clone();
    joints2.swap(0, 1);
    arms.push(Chain::new(rows, lo.clone(), hi.clone(), Convention::Modified).unwrap());
    arms.push(
        Chain::general(joints2, tip, lo, hi)
            .unwrap()
            .with_base(Pose::from_xyz_rpy([0.1, 0.2, 0.3], [0.4, -0.3, 0.2]))
            .unwrap(),
    );
    arms
}

/// The Panda's modified DH table (Franka's documentation; metres) with a
/// 0.107 m flange, limits ±2.8 rad: a 7-joint arm.
fn panda_like() -> Chain {
    use std::f64::consts::FRAC_PI_2 as H;
    let r = |d, a, alpha| crate::DhRow::new(JointKind::Revolute, 0.0, d, a, alpha);
    let rows = vec![
        r(0.333, 0.0, 0.0),
        r(0.0, 0.0, -H),
        r(0.316, 0.0, H),
        r(0.0, 0.0825, H),
        r(0.384, -0.0825, -H),
        r(0.0, 0.0, H),
        r(0.107, 0.088, H),
    ];
    Chain::new(rows, vec![-2.8; 7], vec![2.8; 7], Convention::Modified).unwrap()
}

fn occupied(arm: &Chain, arc: usize, samples: usize, voxel: f64, seed: u64) -> usize {
    let (a, b) = joint_box_bounds(arm, 1 << 20).unwrap();
    let frame = VoxelBox::covering(a, b, voxel).unwrap();
    let inv = 1.0 / voxel;
    let pts = TailPoints::with_stream(arm, SampleStream::with_arc(arm, seed, arc));
    let mut occ = vec![false; frame.len()];
    let mut s = pts.scratch(false);
    for blk in 0..samples.div_ceil(SAMPLE_BLOCK) {
        pts.for_block(blk, (0, samples), &mut s, |ks, v, _, _| {
            for f in &pts.poses[ks] {
                occ[frame.index(&f.apply(v), inv)] = true;
            }
        });
    }
    occ.iter().filter(|&&x| x).count()
}

#[test]
fn product_sampling_finds_as_many_voxels() {
    // Against independent samples (tails of one) at the same budget, where
    // coverage is still growing (1.4 to 13 samples per occupied voxel). The
    // full study (10^7 and 10^8 samples, two voxel sizes, tails of 8 to 256) is
    // in the commit that chose SAMPLE_ARC. Sparser still (4 samples per voxel)
    // the Panda loses 0.64 %.
    let cases = [
        (Chain::paper_arm(), 1.0, 1 << 19),
        (panda_like(), 0.02, 1 << 22),
        (test_arms()[0].clone(), 0.02, 1 << 19),
    ];
    for (arm, voxel, samples) in cases {
        let iid = occupied(&arm, 1, samples, voxel, 0);
        let ours = occupied(&arm, SAMPLE_ARC, samples, voxel, 0);
        assert!(ours as f64 >= 0.995 * iid as f64, "{ours} vs {iid}");
        assert!(samples / iid < 14, "{iid}");
    }
}

#[test]
fn samples_come_from_their_index_alone() {
    for arm in test_arms() {
        let n = arm.dof();
        let (start, k) = (SAMPLE_BLOCK - 37, 64 * SAMPLE_BLOCK + 101);
        let mut all = vec![0.0; k * n];
        sample_configs_into(&arm, 9, start, &mut all);
        for i in (0..k).step_by(1013).chain([0, 1, 36, 37, k - 1]) {
            assert_eq!(sample_config(&arm, 9, start + i), &all[i * n..(i + 1) * n]);
        }
        // Every instruction set gives the same draws.
        let stream = SampleStream::new(&arm, 9);
        let t0 = start / SAMPLE_ARC + 3;
        let mut want = vec![0.0; 300 * n];
        stream.fill_tails(t0, &mut want);
        for isa in crate::simd::Isa::available() {
            let mut part = vec![0.0; 300 * n];
            let head = &mut part[..SAMPLE_CHUNK * n];
            crate::simd::run_with(isa, &FillDraws(&stream, t0), &[], head);
            stream.fill_tails(t0 + SAMPLE_CHUNK, &mut part[SAMPLE_CHUNK * n..]);
            assert_eq!(part, want, "{isa:?}");
        }
        // The scheme of `SampleStream`: tails of SAMPLE_ARC samples share joints
        // 2..n (tail row `(u_0, q_2, ...)`), joint 1 of sample k in stratum k.
        let (lo1, hi1) = (arm.lower()[0], arm.upper()[0]);
        let h = (hi1 - lo1) / SAMPLE_ARC as f64;
        for (r, q) in all.chunks_exact(n).enumerate() {
            let (t, kk) = ((start + r) / SAMPLE_ARC, (start + r) % SAMPLE_ARC);
            if (t0..t0 + 300).contains(&t) {
                let row = &want[(t - t0) * n..(t - t0 + 1) * n];
                assert_eq!(&q[1..], &row[1..]);
                assert_eq!(q[0], (lo1 + (kk as f64 + row[0]) * h).min(hi1));
            }
            let s = (q[0] - lo1) / h;
            assert!(s >= kk as f64 - 1e-9 && s <= kk as f64 + 1.0 + 1e-9, "{r}");
        }
        // Within the limits, and uniform: the mean of each joint near the middle
        // (8 k tails: standard error 0.3 % of the range).
        for (j, (lo, hi)) in arm.lower().iter().zip(arm.upper()).enumerate() {
            let col = all.iter().skip(j).step_by(n);
            assert!(col.clone().all(|x| lo <= x && x <= hi));
            let mean = col.sum::<f64>() / k as f64;
            assert!(
                (mean - 0.5 * (lo + hi)).abs() < 0.015 * (hi - lo),
                "{j}: {mean}"
            );
        }
        assert_ne!(sample_config(&arm, 10, 0), sample_config(&arm, 9, 0));
    }
    // A joint 1 without a range: independent samples (tails of one).
    let mut rows = test_arms()[0].dh_rows().unwrap().to_vec();
    rows[0].kind = JointKind::Revolute;
    let arm = Chain::new(
        rows,
        vec![0.3; 5],
        vec![0.3, 1.0, 1.0, 1.0, 1.0],
        Convention::Standard,
    )
    .unwrap();
    let (a, b) = (sample_config(&arm, 1, 0), sample_config(&arm, 1, 1));
    assert_eq!(a[0], 0.3);
    assert!(a[1..].iter().zip(&b[1..]).all(|(x, y)| x != y));
}

#[test]
fn lane_manipulability_matches_frames_at_every_width() {
    for arm in test_arms() {
        let n = arm.dof();
        let k = 77;
        let mut q = vec![0.0; k * n];
        sample_configs_into(&arm, 3, 0, &mut q);
        let mut pos = vec![0.0; 3 * k];
        arm.position_batch(&q, &mut pos);
        let mut rows = vec![0.0; k * (n + 3)];
        let mut want = vec![0.0; k];
        manipulability_rows(&arm, &q, &pos, &mut rows, &mut want);
        let mut frames = vec![Pose::IDENTITY; n + 1];
        for (i, qi) in q.chunks_exact(n).enumerate() {
            arm.frames_into(qi, &mut frames);
            let w = manipulability_from_frames(&arm, &frames);
            assert!(
                (want[i].sqrt() - w).abs() <= 1e-9 * (1.0 + w),
                "{} vs {w}",
                want[i]
            );
        }
        for isa in crate::simd::Isa::available() {
            let mut w = vec![0.0; k];
            crate::simd::run_with(isa, &ManipRows(&arm), &rows, &mut w);
            assert_eq!(w, want, "{isa:?}");
        }
    }
}

#[test]
fn small_uint_is_the_conversion() {
    for x in [0u64, 1, 2, 3, 1023, 1 << 40, (1 << 52) - 1] {
        assert_eq!(small_uint(x as f64), x as usize);
    }
}

#[test]
fn lane_voxel_index_matches_the_integer_one() {
    let frame = VoxelBox::covering([-3.0, 0.5, -1.0], [2.0, 4.0, 1.5], 0.7).unwrap();
    let inv = 1.0 / frame.voxel;
    let pts: Vec<f64> = (0..3 * 999)
        .map(|i| ((i * 7919) % 1009) as f64 * 0.011 - 5.0)
        .collect();
    for isa in crate::simd::Isa::available() {
        let mut out = vec![0.0; 2 * 999];
        crate::simd::run_with(isa, &VoxelIndex(&frame, inv), &pts, &mut out);
        for (p, o) in pts.chunks_exact(3).zip(out.chunks_exact(2)) {
            let (idx, inside) = frame.index_checked(&[p[0], p[1], p[2]], inv);
            assert_eq!((o[0] as usize, o[1] != 0.0), (idx, inside), "{p:?}");
        }
        assert!(out.chunks_exact(2).any(|o| o[1] == 0.0));
        assert!(out.chunks_exact(2).any(|o| o[1] == 1.0));
    }
}

#[test]
fn sample_map_equals_binning_of_the_samples() {
    for arm in test_arms() {
        let n = arm.dof();
        let k = 30_011;
        let mut q = vec![0.0; k * n];
        sample_configs_into(&arm, 5, 0, &mut q);
        let voxel = arm.reach_bound() / 20.0;
        for manip in [false, true] {
            let map = sample_map(&arm, k, voxel, 5, manip, u64::MAX, None, |_, _| {
                Ok::<(), ()>(())
            })
            .unwrap()
            .unwrap();
            let f = map.frame;
            let inv = 1.0 / f.voxel;
            let mut want = vec![0u32; f.len()];
            let mut best = vec![f64::NEG_INFINITY; f.len()];
            let mut frames = vec![Pose::IDENTITY; n + 1];
            for qi in q.chunks_exact(n) {
                let (idx, inside) = f.index_checked(&arm.position_unchecked(qi), inv);
                assert!(inside);
                want[idx] += 1;
                arm.frames_into(qi, &mut frames);
                best[idx] = best[idx].max(manipulability_from_frames(&arm, &frames));
            }
            assert_eq!(map.counts, Counts::U32(want));
            if let Some(b) = &map.best {
                for (got, w) in b.iter().zip(&best) {
                    assert!(got.is_nan() == w.is_infinite());
                    if w.is_finite() {
                        assert!((got - w).abs() <= 1e-9 * (1.0 + w), "{got} vs {w}");
                    }
                }
            }
        }
    }
}

#[test]
fn joint_box_bound_contains_every_sample() {
    use JointKind::{Prismatic as P, Revolute as R};
    let row = crate::DhRow::new;
    let rows = vec![
        row(R, 0.2, 0.1, 0.4, 0.7),
        row(P, -0.3, 0.2, 0.1, -1.2),
        row(R, 0.5, -0.1, 0.6, 1.1),
        row(R, -0.4, 0.3, 0.2, -0.6),
    ];
    let lo = vec![-3.0, -0.5, -3.0, 0.2];
    let hi = vec![3.0, 0.8, 3.0, 0.2];
    for conv in [Convention::Standard, Convention::Modified] {
        let arm = Chain::new(rows.clone(), lo.clone(), hi.clone(), conv).unwrap();
        for arm in [arm, Chain::paper_arm()] {
            // A deliberately coarse grid: the margin does the work.
            let (a, b) = joint_box_bounds(&arm, 50).unwrap();
            let (sa, sb) = sample_bounds(&arm, 11, 0, 200_000);
            for c in 0..3 {
                assert!(a[c] <= sa[c] && sb[c] <= b[c], "{a:?} {b:?} {sa:?} {sb:?}");
            }
            let vox = (0..3).map(|c| b[c] - a[c]).fold(0.0, f64::max) / 100.0;
            let frame = VoxelBox::covering(a, b, vox).unwrap();
            let mut acc = Accumulator::new(frame, false, 200_000, u64::MAX).unwrap();
            acc.add_samples(&arm, 11, 0, 200_000);
            assert_eq!(acc.outside(), 0);
        }
    }
    // The paper arm's margin uses each joint's own lever (about 15 mm at 2^20
    // grid points; the whole chain's 218 mm as every lever gives 31 mm), against
    // the extremes of 2^22 samples (2^17 tails).
    let arm = Chain::paper_arm();
    let (a, b) = joint_box_bounds(&arm, 1 << 20).unwrap();
    let (sa, sb) = sample_bounds(&arm, 1, 0, 1 << 22);
    for c in 0..3 {
        assert!(a[c] <= sa[c] && sb[c] <= b[c]);
        assert!(
            sa[c] - a[c] < 20.0 && b[c] - sb[c] < 20.0,
            "{a:?} {b:?} {sa:?} {sb:?}"
        );
    }
    // An exact box that is too small is noticed.
    let arm = Chain::paper_arm();
    let frame = VoxelBox::covering([0.0; 3], [1.0; 3], 1.0).unwrap();
    let mut acc = Accumulator::new(frame, false, 1000, u64::MAX).unwrap();
    acc.add_samples(&arm, 0, 0, 1000);
    assert!(acc.outside() > 0);
}

#[test]
fn many_joints_get_the_chain_length_cube() {
    // 2^30 grid points would be needed; the cube of the chain length is used.
    let rows = vec![crate::DhRow::new(JointKind::Revolute, 0.1, 0.2, 1.0, 0.7); 30];
    let arm = Chain::new(rows, vec![-1.0; 30], vec![1.0; 30], Convention::Standard).unwrap();
    let (a, b) = joint_box_bounds(&arm, 1 << 20).unwrap();
    // 30 links of reach |(a, d)| = hypot(1.0, 0.2) each
    let reach = 30.0 * 1.0f64.hypot(0.2);
    assert!(b[0] > reach && b[0] < reach * 1.001, "{b:?}");
    let (sa, sb) = sample_bounds(&arm, 3, 0, 20_000);
    for c in 0..3 {
        assert!(a[c] <= sa[c] && sb[c] <= b[c]);
    }
}

#[test]
fn needed_bytes_covers_the_cropping_phase() {
    let frame = VoxelBox::covering([0.0; 3], [99.0; 3], 1.0).unwrap();
    let len = frame.len() as u64;
    // One thread: its counters plus a whole-box crop.
    assert_eq!(needed_bytes(&frame, true, 1, 10), (16 + 4 + 8) * len);
    assert_eq!(needed_bytes(&frame, false, 4, 10), 4 * 4 * len);
    let big = u32::MAX as u64 + 1;
    assert_eq!(needed_bytes(&frame, false, 1, big), (4 + 8 + 8) * len);
}

#[test]
fn lattice_boxes_round_trip_at_every_voxel_size() {
    // Issue 20, item 1: the box of a map rebuilt from its integers (what the
    // capability pieces get) is the box itself, whatever the voxel size
    // (rebuilding it from coordinates refused 64 of these 380 sizes).
    let (lo, hi) = super::super::capability::tool_bounds(&Chain::paper_arm()).unwrap();
    for k in 1..=380 {
        let voxel = 0.05 * k as f64;
        let b = VoxelBox::covering(lo, hi, voxel).unwrap();
        assert_eq!(
            VoxelBox::from_lattice(b.base, b.dims, voxel).unwrap(),
            b,
            "{voxel}"
        );
    }
    let e = VoxelBox::from_lattice([0; 3], [0, 1, 1], 1.0).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("dims: expected at least one voxel"),
        "{e}"
    );
    assert!(VoxelBox::from_lattice([0; 3], [1 << 20, 1 << 20, 2], 1.0).is_err());
    assert!(VoxelBox::from_lattice([i64::MAX - 1, 0, 0], [4, 1, 1], 1.0).is_err());
    assert!(VoxelBox::from_lattice([0; 3], [1; 3], f64::NAN).is_err());
}

#[test]
fn memory_limit_is_checked_first() {
    let frame = VoxelBox::covering([0.0; 3], [1000.0; 3], 0.1).unwrap();
    let e = Accumulator::new(frame, false, 1, 1 << 20).err().unwrap();
    assert!(matches!(e, Error::MemoryLimit { .. }));
    assert!(VoxelBox::covering([0.0; 3], [1.0; 3], 0.0).is_err());
    assert!(VoxelBox::covering([0.0; 3], [1.0; 3], f64::NAN).is_err());
}
