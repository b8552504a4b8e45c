//! Micro-benchmarks of the batch kernels, without Python: `cargo bench` from `rust/`.
//!
//! For the paper's arm (DH rows) and a 7-joint general chain shaped like a Franka
//! Panda (the URDF model's code path), prints configurations per second of
//! `position_batch_checked` and `fk_batch_checked` (the kernels `Arm.position` and
//! `Arm.fk` run, finiteness check fused) on one thread and on the whole pool, and of the
//! single-call paths in a loop over the same rows, best of five runs, with the
//! pool / one-thread ratio. Quote ratios from one run: the machine this project is
//! measured on is shared. `ARM5DOF_BENCH_ROWS` sets the batch size (default 2^20).
// A one-thread rayon pool for the single-thread figures: a benchmark process
// never forks, so the library's fork-safe pool (par.rs, clippy.toml) is not needed.
#![allow(clippy::disallowed_methods, clippy::disallowed_types)]

use arm5dof::{Chain, Joint, JointKind, Pose};
use std::f64::consts::FRAC_PI_2;
use std::hint::black_box;
use std::time::Instant;

/// The configurations are finite: a batch that says otherwise is a bug.
fn checked(r: arm5dof::Result<()>) {
    r.expect("finite configurations")
}

fn best_rate(rows: usize, mut f: impl FnMut()) -> f64 {
    let best = (0..5)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min);
    rows as f64 / best
}

/// Seven revolute joints about their z axes with the Panda's alternating ±90°
/// link twists and offsets (metres), a flange-to-tool-point tip: the general path.
fn panda_like() -> Chain {
    let origins = [
        ([0.0, 0.0, 0.333], [0.0, 0.0, 0.0]),
        ([0.0, 0.0, 0.0], [-FRAC_PI_2, 0.0, 0.0]),
        ([0.0, -0.316, 0.0], [FRAC_PI_2, 0.0, 0.0]),
        ([0.0825, 0.0, 0.0], [FRAC_PI_2, 0.0, 0.0]),
        ([-0.0825, 0.384, 0.0], [-FRAC_PI_2, 0.0, 0.0]),
        ([0.0, 0.0, 0.0], [FRAC_PI_2, 0.0, 0.0]),
        ([0.088, 0.0, 0.0], [FRAC_PI_2, 0.0, 0.0]),
    ];
    let joints = origins
        .iter()
        .map(|&(xyz, rpy)| Joint {
            kind: JointKind::Revolute,
            origin: Pose::from_xyz_rpy(xyz, rpy),
            axis: [0.0, 0.0, 1.0],
        })
        .collect();
    let tip = Pose::from_xyz_rpy([0.0, 0.0, 0.2104], [0.0, 0.0, -0.785]);
    Chain::general(joints, tip, vec![-2.8; 7], vec![2.8; 7]).expect("a valid chain")
}

fn configs(arm: &Chain, rows: usize) -> Vec<f64> {
    let n = arm.dof();
    (0..rows * n)
        .map(|k| {
            let j = k % n;
            let u = ((k * 7919) % 10_007) as f64 / 10_007.0;
            arm.lower()[j] + u * (arm.upper()[j] - arm.lower()[j])
        })
        .collect()
}

fn bench_arm(name: &str, arm: &Chain, rows: usize, one: &rayon::ThreadPool) {
    let n = arm.dof();
    let qs = configs(arm, rows);
    let mut pos = vec![0.0; rows * 3];
    let mut fk = vec![0.0; rows * 16];
    let threads = rayon::current_num_threads();
    let report = |what: &str, rate: f64| println!("{name:<12} {what:<30} {:8.1} M/s", rate / 1e6);
    report(
        "position single calls",
        best_rate(rows, || {
            for (q, o) in qs.chunks_exact(n).zip(pos.chunks_exact_mut(3)) {
                o.copy_from_slice(&arm.position_unchecked(black_box(q)));
            }
        }),
    );
    let p1 = best_rate(rows, || {
        one.install(|| checked(arm.position_batch_checked(black_box(&qs), &mut pos, "q")))
    });
    report("position_batch, 1 thread", p1);
    let pn = best_rate(rows, || {
        checked(arm.position_batch_checked(black_box(&qs), &mut pos, "q"))
    });
    report(&format!("position_batch, {threads} threads"), pn);
    report(
        "fk single calls",
        best_rate(rows, || {
            for (q, o) in qs.chunks_exact(n).zip(fk.chunks_exact_mut(16)) {
                arm.fk_unchecked(black_box(q)).write_row_major(o);
            }
        }),
    );
    let f1 = best_rate(rows, || {
        one.install(|| checked(arm.fk_batch_checked(black_box(&qs), &mut fk, "q")))
    });
    report("fk_batch, 1 thread", f1);
    let fnn = best_rate(rows, || {
        checked(arm.fk_batch_checked(black_box(&qs), &mut fk, "q"))
    });
    report(&format!("fk_batch, {threads} threads"), fnn);
    println!(
        "{name:<12} {threads} threads / 1: position {:.2}x, fk {:.2}x",
        pn / p1,
        fnn / f1
    );
}

fn main() {
    let rows = std::env::var("ARM5DOF_BENCH_ROWS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1 << 20);
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("a one-thread pool");
    bench_arm("paper (DH)", &Chain::paper_arm(), rows, &one);
    bench_arm("Panda-like", &panda_like(), rows, &one);
}
