use arm5dof::ik::{IkOptions, Target, IkReport, Reason};
use arm5dof::Chain;
fn main() {
    let arm = Chain::paper_arm();
    let mut s: u64 = 12345;
    let mut rnd = || { s ^= s << 13; s ^= s >> 7; s ^= s << 17; (s >> 11) as f64 / (1u64<<53) as f64 };
    let n = 10000;
    let mut targets = vec![];
    for _ in 0..n {
        let q: Vec<f64> = (0..5).map(|i| arm.lower()[i] + (arm.upper()[i]-arm.lower()[i]) * rnd()).collect();
        targets.push(Target::Position(arm.position(&q).unwrap()));
    }
    let opts = IkOptions::default();
    let mut qs = vec![0.0; n*5];
    let mut reps = vec![IkReport{success:false,position_error:0.0,orientation_error:0.0,iterations:0,restarts:0,reason:Reason::Converged}; n];
    let t0 = std::time::Instant::now();
    arm.ik_batch(&targets, None, &opts, &mut qs, &mut reps).unwrap();
    let dt = t0.elapsed();
    let ok = reps.iter().filter(|r| r.success && r.position_error <= 1e-6).count();
    let first = reps.iter().filter(|r| r.success && r.restarts == 0).count();
    let it: usize = reps.iter().map(|r| r.iterations).sum();
    let maxe = reps.iter().filter(|r| r.success).map(|r| r.position_error).fold(0.0, f64::max);
    println!("ok {ok}/{n} first-attempt {first} mean iters {} maxerr {maxe:e} time {:?} ({:.0}/s)", it as f64 / n as f64, dt, n as f64 / dt.as_secs_f64());
    for r in reps.iter().filter(|r| !r.success).take(5) { println!("{r:?}"); }
    let mut c = std::collections::HashMap::new();
    for r in &reps { *c.entry(r.reason.as_str()).or_insert(0) += 1; }
    println!("{c:?}");
}
