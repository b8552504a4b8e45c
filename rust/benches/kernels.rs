//! Micro-benchmarks of the batch kernels, without Python: `cargo bench` from `rust/`.
//!
//! Prints configurations per second of `position_batch` and `fk_batch` on one
//! thread and on the whole pool, and of the single-call path (`position_unchecked`
//! in a loop) for the same rows, best of five runs. Quote ratios from one run: the
//! machine this project is measured on is shared.

use arm5dof::Chain;
use std::hint::black_box;
use std::time::Instant;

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

fn main() {
    let arm = Chain::paper_arm();
    let n = arm.dof();
    let rows = 1 << 20;
    let qs: Vec<f64> = (0..rows * n)
        .map(|k| {
            let j = k % n;
            let u = ((k * 7919) % 10_007) as f64 / 10_007.0;
            arm.lower()[j] + u * (arm.upper()[j] - arm.lower()[j])
        })
        .collect();
    let mut pos = vec![0.0; rows * 3];
    let mut fk = vec![0.0; rows * 16];
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("a one-thread pool");
    let threads = rayon::current_num_threads();
    let report = |name: &str, rate: f64| println!("{name:<28} {:8.1} M/s", rate / 1e6);
    report(
        "position single calls",
        best_rate(rows, || {
            for (q, o) in qs.chunks_exact(n).zip(pos.chunks_exact_mut(3)) {
                o.copy_from_slice(&arm.position_unchecked(black_box(q)));
            }
        }),
    );
    report(
        "position_batch, 1 thread",
        best_rate(rows, || {
            one.install(|| arm.position_batch(black_box(&qs), &mut pos))
        }),
    );
    report(
        &format!("position_batch, {threads} threads"),
        best_rate(rows, || arm.position_batch(black_box(&qs), &mut pos)),
    );
    report(
        "fk_batch, 1 thread",
        best_rate(rows, || {
            one.install(|| arm.fk_batch(black_box(&qs), &mut fk))
        }),
    );
    report(
        &format!("fk_batch, {threads} threads"),
        best_rate(rows, || arm.fk_batch(black_box(&qs), &mut fk)),
    );
}
