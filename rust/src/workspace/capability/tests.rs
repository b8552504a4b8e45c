use super::*;

/// The neighbours of a direction as the original search over every other
/// direction finds them: nearest first, ties to the lower index.
fn brute_neighbours(d: &[[f64; 3]], j: usize) -> Vec<u32> {
    let mut others: Vec<u32> = (0..d.len() as u32).filter(|&k| k as usize != j).collect();
    others.sort_by(|a, b| {
        dot(&d[j], &d[*b as usize])
            .total_cmp(&dot(&d[j], &d[*a as usize]))
            .then(a.cmp(b))
    });
    others.truncate(NEIGHBOURS);
    others
}

#[test]
fn table_and_neighbours_equal_a_search_of_every_direction() {
    let mut x = 99u64;
    let mut next = || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    // Uniform sets, one of the largest size, and a clustered explicit set
    // (the buckets are sized for a uniform one) with exact duplicates (ties).
    let mut clustered: Vec<[f64; 3]> = (0..300)
        .map(|_| normalized([1.0, 0.05 * next(), 0.05 * next()]))
        .collect();
    clustered.extend((0..50).map(|_| normalized([next(), next(), next()])));
    clustered.extend_from_within(..20);
    let sets = [
        Directions::fibonacci(3).unwrap(),
        Directions::fibonacci(777).unwrap(),
        Directions::fibonacci(MAX_DIRECTIONS).unwrap(),
        Directions::new(&clustered).unwrap(),
    ];
    for d in &sets {
        let s = d.as_slice();
        let nb = d.neighbours();
        for j in (0..s.len()).step_by(s.len() / 50 + 1) {
            assert_eq!(nb[j], brute_neighbours(s, j), "{} directions, {j}", s.len());
        }
        for _ in 0..2000 {
            let p = [next(), next(), next()];
            let best = (1..s.len()).fold(0, |b, k| {
                if dot(&p, &s[k]) > dot(&p, &s[b]) {
                    k
                } else {
                    b
                }
            });
            assert_eq!(d.nearest(&p), best, "{} directions, {p:?}", s.len());
        }
    }
}

#[test]
fn nearest_equals_brute_force() {
    let mut x = 12345u64;
    let mut next = || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    for count in [1, 2, 7, 50, 200, 1000] {
        let d = Directions::fibonacci(count).unwrap();
        let mut probes: Vec<[f64; 3]> = (0..20_000).map(|_| [next(), next(), next()]).collect();
        // Face edges and corners, where the cell lookup clamps.
        probes.extend([
            [1.0, 1.0, 1.0],
            [1.0, -1.0, 0.0],
            [0.0, 0.0, -1.0],
            [-1.0, 1.0, 1.0],
        ]);
        for p in probes {
            if dot(&p, &p) == 0.0 {
                continue;
            }
            let mut best = 0;
            for k in 1..count {
                if dot(&p, &d.as_slice()[k]) > dot(&p, &d.as_slice()[best]) {
                    best = k;
                }
            }
            assert_eq!(d.nearest(&p), best, "{count} {p:?}");
        }
    }
}

#[test]
fn breadth_first_visits_every_direction_once() {
    for count in [1, 2, 9, 200] {
        let d = Directions::fibonacci(count).unwrap();
        let mut order = d.breadth_first();
        assert_eq!(order[0], 0);
        order.sort_unstable();
        assert_eq!(order, (0..count).collect::<Vec<_>>());
        let nb = d.neighbours();
        assert!(nb.iter().all(|l| l.len() == NEIGHBOURS.min(count - 1)));
    }
}

#[test]
fn fibonacci_is_unit_and_checked() {
    let d = Directions::fibonacci(300).unwrap();
    for v in d.as_slice() {
        assert!((dot(v, v) - 1.0).abs() < 1e-12);
    }
    assert!(Directions::fibonacci(0).is_err());
    assert!(Directions::fibonacci(MAX_DIRECTIONS + 1).is_err());
    assert!(Directions::new(&[[1.0, 0.0, 0.0], [0.0, 2.0, 0.0]]).is_err());
    assert!(Directions::new(&[[f64::NAN, 0.0, 0.0]]).is_err());
}

#[test]
fn target_frames_are_rotations_with_the_axis() {
    for s in [
        [0.0, 0.0, 1.0],
        [1.0, 0.0, 0.0],
        normalized([0.3, -0.5, 0.8]),
    ] {
        for axis in ["x", "y", "z", "-x", "-y", "-z"] {
            let a = ApproachAxis::parse(axis).unwrap();
            let Target::Pose(p) = a.target([1.0, 2.0, 3.0], &s) else {
                panic!("pose expected")
            };
            let got = a.of(&p);
            assert!((dot(&got, &s) - 1.0).abs() < 1e-12);
            assert!((dot(&cross(&p.x, &p.y), &p.z) - 1.0).abs() < 1e-12);
            assert!(dot(&p.x, &p.y).abs() < 1e-12 && dot(&p.y, &p.z).abs() < 1e-12);
        }
    }
    assert!(ApproachAxis::parse("w").is_err());
}

#[test]
fn samples_split_equal_whole() {
    let arm = Chain::paper_arm();
    let (lo, hi) = super::super::sampling::joint_box_bounds(&arm, 4096).unwrap();
    let frame = VoxelBox::covering(lo, hi, 20.0).unwrap();
    let dirs = Directions::fibonacci(70).unwrap();
    let mut a = CapAccumulator::new(frame, dirs.clone(), ApproachAxis::Z, true, u64::MAX).unwrap();
    a.add_samples(&arm, 3, 0, 30_000);
    let mut b = CapAccumulator::new(frame, dirs, ApproachAxis::Z, true, u64::MAX).unwrap();
    b.add_samples(&arm, 3, 0, 10_001);
    b.add_samples(&arm, 3, 10_001, 30_000);
    let (x, y) = (a.finish(), b.finish());
    assert_eq!(x, y);
    assert!(x.iter().any(|&w| w != 0));
}

#[test]
fn cropping_keeps_every_bit_on_the_lattice() {
    let arm = Chain::paper_arm();
    let (lo, hi) = tool_bounds(&arm).unwrap();
    let frame = VoxelBox::covering(lo, hi, 9.0).unwrap();
    let dirs = Directions::fibonacci(70).unwrap();
    let new = || CapAccumulator::new(frame, dirs.clone(), ApproachAxis::Z, true, u64::MAX);
    let (mut a, mut b) = (new().unwrap(), new().unwrap());
    a.add_samples(&arm, 5, 0, 20_000);
    b.add_samples(&arm, 5, 0, 20_000);
    let (w, full) = (a.words(), a.finish());
    let (cropped, bits) = b.finish_cropped().unwrap();
    assert!(cropped.len() < frame.len());
    // Every voxel of the whole box, by lattice index: set where the crop has it.
    for v in 0..frame.len() {
        let (d1, d2) = (frame.dims[1], frame.dims[2]);
        let ijk = [v / (d1 * d2), (v / d2) % d1, v % d2];
        let at: [i64; 3] = std::array::from_fn(|c| frame.base[c] + ijk[c] as i64 - cropped.base[c]);
        let inside = (0..3).all(|c| at[c] >= 0 && (at[c] as usize) < cropped.dims[c]);
        let word = &full[v * w..(v + 1) * w];
        if inside {
            let k = ((at[0] as usize * cropped.dims[1]) + at[1] as usize) * cropped.dims[2]
                + at[2] as usize;
            assert_eq!(word, &bits[k * w..(k + 1) * w]);
        } else {
            assert!(word.iter().all(|&x| x == 0));
        }
    }
    // No direction anywhere: one empty voxel at the box's corner.
    let (one, none) = new().unwrap().finish_cropped().unwrap();
    assert_eq!((one.dims, one.base, none.len()), ([1; 3], frame.base, w));
    // The copy is checked against the budget.
    let small = CapAccumulator::new(
        frame,
        dirs.clone(),
        ApproachAxis::Z,
        false,
        capability_bytes(&frame, 70, 1) + 8 * w as u64,
    );
    // The bits and a copy of the one (empty) voxel kept fit; one byte less not.
    let e = small.unwrap().finish_cropped();
    assert!(e.is_ok());
    let tight = CapAccumulator::new(
        frame,
        dirs,
        ApproachAxis::Z,
        false,
        capability_bytes(&frame, 70, 1) + 8 * w as u64 - 1,
    );
    assert!(matches!(
        tight.unwrap().finish_cropped(),
        Err(Error::MemoryLimit { .. })
    ));
}

/// A 6-DOF arm with a spherical wrist (mm), limits ±180°: the IK method's
/// claims are a solid part of its voxel × direction pairs.
fn six_dof() -> Chain {
    use crate::{Convention, DhRow, JointKind};
    let deg = std::f64::consts::PI / 180.0;
    let rows = [
        (0.0, 0.0, 0.0, 90.0),
        (0.0, 0.0, 100.0, 0.0),
        (90.0, 0.0, 0.0, 90.0),
        (0.0, 100.0, 0.0, -90.0),
        (0.0, 0.0, 0.0, 90.0),
        (0.0, 30.0, 0.0, 0.0),
    ]
    .iter()
    .map(|&(t, d, a, al)| DhRow::new(JointKind::Revolute, t * deg, d, a, al * deg))
    .collect();
    let lim = 180.0 * deg;
    Chain::new(rows, vec![-lim; 6], vec![lim; 6], Convention::Standard).unwrap()
}

#[test]
fn ik_split_equals_whole_and_claims_hold() {
    let arm = six_dof();
    let (lo, hi) = tool_bounds(&arm).unwrap();
    let frame = VoxelBox::covering(lo, hi, 50.0).unwrap();
    let dirs = Directions::fibonacci(20).unwrap();
    let opts = IkOptions {
        restarts: 2,
        tol: 1e-6,
        orientation_tol: 1e-6,
        ..IkOptions::default()
    };
    let n = frame.len();
    let mut a = CapAccumulator::new(frame, dirs.clone(), ApproachAxis::Z, false, u64::MAX).unwrap();
    a.add_ik(&arm, 0, n, &opts).unwrap();
    let mut b = CapAccumulator::new(frame, dirs.clone(), ApproachAxis::Z, false, u64::MAX).unwrap();
    b.add_ik(&arm, 0, n / 3, &opts).unwrap();
    b.add_ik(&arm, n / 3, n, &opts).unwrap();
    let nz = frame.dims[2];
    // The witnesses: every claimed pair with its configuration.
    let claims: Vec<_> = (0..n / nz)
        .flat_map(|r| a.ik_row(&arm, r, &opts).unwrap())
        .collect();
    let (x, y) = (a.finish(), b.finish());
    assert_eq!(x, y);
    let mut want = vec![0u64; x.len()];
    for (v, j, q) in &claims {
        want[*v] |= 1 << j;
        assert!(arm.within_limits(q, 0.0));
        let p = arm.fk_unchecked(q);
        let c = frame.center(*v);
        let err = (0..3)
            .map(|i| (p.translation[i] - c[i]).powi(2))
            .sum::<f64>();
        assert!(
            err.sqrt() <= opts.tol,
            "{v} {j}: position error {}",
            err.sqrt()
        );
        let s = dirs.as_slice()[*j];
        assert!(angle(&ApproachAxis::Z.of(&p), &s) <= 1e-5, "{v} {j}: axis");
    }
    assert_eq!(x, want);
    assert!(claims.len() > 1000, "{} claims", claims.len());
    // Sliced by a deadline that has passed: a few rows per call, same bits.
    let mut c = CapAccumulator::new(frame, dirs.clone(), ApproachAxis::Z, false, u64::MAX).unwrap();
    let (mut at, mut calls) = (n / 3, 0);
    c.add_ik(&arm, 0, at, &opts).unwrap();
    while at < n {
        let next = c
            .add_ik_until(&arm, at, n, &opts, Some(Instant::now()))
            .unwrap();
        assert!(next > at && next <= n);
        (at, calls) = (next, calls + 1);
    }
    assert!(calls > 1);
    assert_eq!(c.total(), (n * dirs.len()) as u64);
    assert_eq!(c.finish(), x);
}

#[test]
fn memory_limit_is_checked_first() {
    let frame = VoxelBox::covering([0.0; 3], [1000.0; 3], 1.0).unwrap();
    let dirs = Directions::fibonacci(200).unwrap();
    let e = CapAccumulator::new(frame, dirs, ApproachAxis::Z, false, 1 << 20).err();
    assert!(matches!(e, Some(Error::MemoryLimit { .. })));
}
