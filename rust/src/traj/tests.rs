use super::path::{pchip_slopes, spline_slopes};
use super::*;

/// Value, velocity and acceleration of interval `i`, joint `j` at local time `tau`.
fn eval(r: &TimeOptimal, i: usize, j: usize, tau: f64) -> [f64; 3] {
    let n = r.path.n;
    let m = r.sdd.len();
    let c = |p: usize| r.coeffs[(DEGREE - p) * m * n + i * n + j];
    let mut out = [0.0; 3];
    for p in 0..=DEGREE {
        let pf = p as f64;
        out[0] += c(p) * tau.powi(p as i32);
        if p >= 1 {
            out[1] += pf * c(p) * tau.powi(p as i32 - 1);
        }
        if p >= 2 {
            out[2] += pf * (pf - 1.0) * c(p) * tau.powi(p as i32 - 2);
        }
    }
    out
}

/// Deterministic pseudo-random numbers in [0, 1) (seed 42).
fn lcg(state: &mut u64) -> f64 {
    *state = state
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    (*state >> 11) as f64 / (1u64 << 53) as f64
}

fn check_dense(r: &TimeOptimal, q: &[f64], lim: &Limits<'_>) {
    let n = r.path.n;
    for i in 0..r.sdd.len() {
        let h = r.t_grid[i + 1] - r.t_grid[i];
        assert!(h > 0.0);
        for s in 0..=20 {
            let tau = h * s as f64 / 20.0;
            for j in 0..n {
                let [_, v, a] = eval(r, i, j, tau);
                assert!(v.abs() <= lim.vmax[j] * (1.0 + 1e-9), "v {v} at {i}");
                assert!(a.abs() <= lim.amax[j] * (1.0 + 1e-9), "a {a} at {i}");
                assert!(v.abs() <= r.peak_qd[j] * (1.0 + 1e-9) + 1e-12);
            }
        }
    }
    for (k, &g) in r.knot_grid.iter().enumerate() {
        for j in 0..n {
            let v = if g < r.sdd.len() {
                eval(r, g, j, 0.0)[0]
            } else {
                let h = r.t_grid[g] - r.t_grid[g - 1];
                eval(r, g - 1, j, h)[0]
            };
            assert!((v - q[k * n + j]).abs() <= 1e-9 * (1.0 + q[k * n + j].abs()));
        }
    }
}

#[test]
fn straight_line_matches_the_bang_bang_optimum() {
    // one joint, two knots: the path is a line, the optimum is a triangle or
    // trapezoid in velocity with a known duration
    for (dist, v, a) in [(1.0, 10.0, 2.0), (5.0, 1.0, 2.0), (0.3, 0.5, 4.0)] {
        let lim = Limits {
            vmax: &[v],
            amax: &[a],
            lower: None,
            upper: None,
        };
        let r = time_optimal(
            &[0.0, dist],
            1,
            &lim,
            &Options {
                per_segment: 400,
                ..Options::default()
            },
        )
        .unwrap();
        let exact = if dist >= v * v / a {
            dist / v + v / a
        } else {
            2.0 * (dist / a).sqrt()
        };
        assert!(
            (r.duration() - exact).abs() <= 2e-3 * exact,
            "{} vs {exact}",
            r.duration()
        );
        assert!(r.duration() >= exact * (1.0 - 1e-9));
        check_dense(&r, &[0.0, dist], &lim);
    }
}

#[test]
fn one_segment_one_step_is_still_two_grid_steps() {
    // the triangle's switch at mid-path is a grid point: the duration is exact
    let lim = Limits {
        vmax: &[10.0],
        amax: &[2.0],
        lower: None,
        upper: None,
    };
    let one = Options {
        per_segment: 1,
        ..Options::default()
    };
    let r = time_optimal(&[0.0, 2.0], 1, &lim, &one).unwrap();
    assert_eq!(r.sdd.len(), 2);
    assert!((r.duration() - 2.0 * (2.0_f64 / 2.0).sqrt()).abs() < 1e-8);
}

#[test]
fn random_paths_respect_every_limit_and_pass_every_knot() {
    let mut st = 42u64;
    for case in 0..40 {
        let n = 1 + case % 6;
        let nk = 2 + (case * 7) % 15;
        let lower: Vec<f64> = (0..n).map(|_| -1.0 - lcg(&mut st)).collect();
        let upper: Vec<f64> = (0..n).map(|_| 1.0 + lcg(&mut st)).collect();
        let q: Vec<f64> = (0..nk * n)
            .map(|i| {
                let j = i % n;
                // a third of the knots sit on a limit
                match (lcg(&mut st) * 6.0) as u32 {
                    0 => lower[j],
                    1 => upper[j],
                    _ => lower[j] + (upper[j] - lower[j]) * lcg(&mut st),
                }
            })
            .collect();
        let mut q = q;
        for k in 1..nk {
            if q[k * n..(k + 1) * n] == q[(k - 1) * n..k * n] {
                q[k * n] = 0.5 * (lower[0] + upper[0]); // no repeated knots
            }
        }
        let vmax: Vec<f64> = (0..n).map(|_| 0.2 + 2.0 * lcg(&mut st)).collect();
        let amax: Vec<f64> = (0..n).map(|_| 0.2 + 5.0 * lcg(&mut st)).collect();
        let lim = Limits {
            vmax: &vmax,
            amax: &amax,
            lower: Some(&lower),
            upper: Some(&upper),
        };
        let shape = if case % 2 == 0 {
            Shape::Spline
        } else {
            Shape::Pchip
        };
        let opts = Options {
            shape,
            ..Options::default()
        };
        let r = time_optimal(&q, n, &lim, &opts).unwrap();
        check_dense(&r, &q, &lim);
        // PCHIP: inside the box of every segment's two knots; spline: the limits
        for k in 0..nk - 1 {
            for j in 0..n {
                let (a, b) = (q[k * n + j], q[(k + 1) * n + j]);
                let (lo, hi) = match shape {
                    Shape::Pchip => (a.min(b), a.max(b)),
                    Shape::Spline => (lower[j], upper[j]),
                };
                let h = r.path.s[k + 1] - r.path.s[k];
                for s in 0..=50 {
                    let v = r.path.taylor(k, j, h * s as f64 / 50.0)[0];
                    assert!(
                        v >= lo - 1e-12 && v <= hi + 1e-12,
                        "{v} outside [{lo}, {hi}]"
                    );
                }
            }
        }
        // no faster than each segment alone at full speed, no slower than stopping
        let lower_bound: f64 = (0..nk - 1)
            .map(|k| {
                (0..n)
                    .map(|j| (q[(k + 1) * n + j] - q[k * n + j]).abs() / vmax[j])
                    .fold(0.0, f64::max)
            })
            .sum();
        let stop_and_go: f64 = (0..nk - 1)
            .map(|k| {
                (0..n)
                    .map(|j| {
                        let d = (q[(k + 1) * n + j] - q[k * n + j]).abs();
                        (1.5 * d / vmax[j]).max((6.0 * d / amax[j]).sqrt())
                    })
                    .fold(0.0, f64::max)
            })
            .sum();
        assert!(r.duration() >= lower_bound * (1.0 - 1e-12));
        assert!(
            r.duration() <= stop_and_go * (1.0 + 1e-9),
            "{} > {stop_and_go}",
            r.duration()
        );
    }
}

#[test]
fn pchip_slopes_match_hand_values() {
    // unit steps, secants 1 and 3: weighted harmonic mean 6 / (3 / 1 + 3 / 3) = 1.5;
    // three-point ends (3 * 1 - 3) / 2 = 0 and (3 * 3 - 1) / 2 = 4
    assert_eq!(pchip_slopes(&[1.0, 1.0], &[1.0, 3.0]), vec![0.0, 1.5, 4.0]);
    // a local extremum gets slope 0; the ends (3 - (-1)) / 2 = 2 <= 3 |secant|
    assert_eq!(
        pchip_slopes(&[1.0, 1.0], &[1.0, -1.0]),
        vec![2.0, 0.0, -2.0]
    );
    // ends limited to 3 |secant| when the secants change sign: (3 * 1 + 9) / 2 = 6 -> 3
    assert_eq!(pchip_slopes(&[1.0, 1.0], &[1.0, -9.0])[0], 3.0);
    // natural spline through 0, 1, 0 on unit steps: slopes 3/2, 0, -3/2
    assert_eq!(
        spline_slopes(&[1.0, 1.0], &[1.0, -1.0]),
        vec![1.5, 0.0, -1.5]
    );
    // chord-length parameter: knots 0, 1, 4 give s = 0, 1, 4 and slope 1 everywhere
    let p = KnotPath::new(&[0.0, 1.0, 4.0], 1, &[1.0], Shape::Pchip, None, None).unwrap();
    assert_eq!(p.s, vec![0.0, 1.0, 4.0]);
    assert!(p.d.iter().all(|d| (d - 1.0).abs() < 1e-15));
}

#[test]
fn bad_input_is_an_error() {
    let lim = Limits {
        vmax: &[1.0],
        amax: &[1.0],
        lower: Some(&[0.0]),
        upper: Some(&[1.0]),
    };
    let o = Options::default();
    assert!(matches!(
        time_optimal(&[0.0, 0.0], 1, &lim, &o),
        Err(Error::OutOfRange {
            name: "q_knots",
            ..
        })
    ));
    assert!(matches!(
        time_optimal(&[0.0, 2.0], 1, &lim, &o),
        Err(Error::OutOfRange {
            name: "q_knots",
            ..
        })
    ));
    assert!(matches!(
        time_optimal(&[0.0], 1, &lim, &o),
        Err(Error::OutOfRange { .. })
    ));
    assert!(matches!(
        time_optimal(&[0.0, f64::NAN], 1, &lim, &o),
        Err(Error::NonFiniteBatch { .. })
    ));
    let bad = Limits {
        vmax: &[f64::INFINITY],
        ..lim
    };
    assert!(matches!(
        time_optimal(&[0.0, 1.0], 1, &bad, &o),
        Err(Error::OutOfRange { name: "vmax", .. })
    ));
    let zero = Options {
        per_segment: 0,
        ..Options::default()
    };
    assert!(matches!(
        time_optimal(&[0.0, 1.0], 1, &lim, &zero),
        Err(Error::OutOfRange {
            name: "per_segment",
            ..
        })
    ));
    let huge = Options {
        per_segment: usize::MAX,
        ..Options::default()
    };
    assert!(time_optimal(&[0.0, 1.0, 0.5], 1, &lim, &huge).is_err());
}

#[test]
fn tool_speed_limit_holds_on_the_checked_points_and_is_named() {
    let chain = crate::model::Chain::paper_arm();
    let n = chain.dof();
    let q = [
        0.2, 80.0, 0.3, 0.2, 0.1, //
        0.5, 120.0, 0.5, 0.3, 0.2, //
        0.8, 150.0, 0.4, 0.5, 0.3,
    ];
    let lim = Limits {
        vmax: &[1.0, 100.0, 1.0, 1.0, 1.0],
        amax: &[2.0, 200.0, 2.0, 2.0, 2.0],
        lower: None,
        upper: None,
    };
    let free = time_optimal(&q, n, &lim, &Options::default()).unwrap();
    // the tool speed of the joint-limited profile, from FK differences on the grid
    let speed_of = |r: &TimeOptimal| {
        let mut fastest = 0.0_f64;
        for i in 0..r.sdd.len() {
            let h = r.t_grid[i + 1] - r.t_grid[i];
            let at = |tau: f64| -> Vec<f64> { (0..n).map(|j| eval(r, i, j, tau)[0]).collect() };
            let (a, b) = (
                chain.position(&at(0.0)).unwrap(),
                chain.position(&at(h)).unwrap(),
            );
            let d = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
            fastest = fastest.max(d / h);
        }
        fastest
    };
    let limit = 0.5 * speed_of(&free);
    let tool = Tool {
        chain: &chain,
        limits: ToolLimits {
            speed: Some(limit),
            ..ToolLimits::default()
        },
    };
    let never = |_: u64, _: u64| Ok::<(), std::convert::Infallible>(());
    let Ok(r) = time_optimal_tool_watched(&q, n, &lim, Some(&tool), &Options::default(), never);
    let r = r.unwrap();
    check_dense(&r, &q, &lim);
    assert!(speed_of(&r) <= limit * (1.0 + 1e-9));
    assert!(r.peak_tool[0] <= limit * (1.0 + 1e-9) && r.peak_tool[0] >= 0.99 * limit);
    assert!(r.duration() > free.duration());
    let code = (2 * n) as u32;
    assert!(r.active.contains(&code));
    assert_eq!(Constraint::from_code(code, n), Constraint::ToolSpeed);
    // a tool limit out of range is an input error naming it
    let bad = Tool {
        chain: &chain,
        limits: ToolLimits {
            angular_speed: Some(-1.0),
            ..ToolLimits::default()
        },
    };
    let Ok(e) = time_optimal_tool_watched(&q, n, &lim, Some(&bad), &Options::default(), never);
    assert!(matches!(
        e,
        Err(Error::OutOfRange {
            name: "tool_angular_speed",
            ..
        })
    ));
}
