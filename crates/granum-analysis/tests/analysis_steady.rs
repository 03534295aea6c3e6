//! Steady-state detection on synthetic block series.

use granum_analysis::steady::{
    detect_steady, BlockSeries, SteadyError, SteadyOptions, SteadyOutcome,
};
use granum_rng::SplitMix64;

/// splitmix64 + Box–Muller: deterministic standard normal deviates.
struct Normal(SplitMix64);

impl Normal {
    fn new(seed: u64) -> Self {
        Self(SplitMix64::new(seed))
    }
    fn next(&mut self) -> f64 {
        // the open-interval draw: u is never 0, so ln(u) is finite
        let (u, v) = (self.0.next_f64_open(), self.0.next_f64_open());
        (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
    }
}

fn series(
    name: &str,
    n: usize,
    dt: f64,
    seed: u64,
    f: impl Fn(f64) -> f64,
    sigma: f64,
) -> BlockSeries {
    let mut r = Normal::new(seed);
    let t: Vec<f64> = (0..n).map(|k| k as f64 * dt).collect();
    let v = t.iter().map(|&t| f(t) + sigma * r.next()).collect();
    BlockSeries::new(name, t, v)
}

#[test]
fn exponential_relaxation_starts_after_the_transient() {
    // y = 10 + 1.0 exp(-t/400) + 0.1 noise; blocks of 100 time units, t = 0 ... 3900.
    // A 2-sigma test cannot see a leftover much below 2-3 sigma in one block, so
    // "after the transient" is checked as: at least one relaxation time, leftover at
    // the start <= 3 sigma, and the bias of the averaged window mean <= 2.5 of its
    // standard errors (a 400-seed simulation of the same rule gave at most 2.19).
    let (amp, tau, sigma, n) = (1.0, 400.0, 0.1, 40usize);
    let mut starts = Vec::new();
    let mut worst_bias: f64 = 0.0;
    for seed in 1..=40 {
        let s = series(
            "wall_shear_force",
            n,
            100.0,
            seed,
            |t| 10.0 + amp * (-t / tau).exp(),
            sigma,
        );
        let d = detect_steady(&[s], &SteadyOptions::default()).unwrap();
        let ts = d
            .start_time()
            .unwrap_or_else(|| panic!("seed {seed}: {}", d.text()));
        let j = (ts / 100.0).round() as usize;
        let m = (n - j) as f64;
        let bias = (j..n)
            .map(|k| amp * (-(k as f64) * 100.0 / tau).exp())
            .sum::<f64>()
            / m;
        let bias_in_se = bias / (sigma / m.sqrt());
        worst_bias = worst_bias.max(bias_in_se);
        assert!(ts >= tau, "seed {seed}: start {ts}\n{}", d.text());
        assert!(
            amp * (-ts / tau).exp() <= 3.0 * sigma,
            "seed {seed}: start {ts}"
        );
        assert!(
            bias_in_se <= 2.5,
            "seed {seed}: start {ts}, bias {bias_in_se} se"
        );
        assert!(ts <= 2000.0, "seed {seed}: start {ts}");
        starts.push(ts);
    }
    let mean = starts.iter().sum::<f64>() / starts.len() as f64;
    eprintln!(
        "steady: exponential (A = 10 sigma, tau = 400): starts over 40 seeds min {} mean {mean:.0} max {}; worst window-mean bias {worst_bias:.2} se",
        starts.iter().cloned().fold(f64::INFINITY, f64::min),
        starts.iter().cloned().fold(0.0, f64::max)
    );
}

#[test]
fn constant_plus_noise_starts_at_the_beginning() {
    let s = series("s_over_d", 30, 250.0, 7, |_| 4.5, 0.2);
    let d = detect_steady(&[s], &SteadyOptions::default()).unwrap();
    assert_eq!(
        d.outcome,
        SteadyOutcome::Steady { start_time: 0.0 },
        "{}",
        d.text()
    );
    // Over many noise realisations: the full series is accepted in most (the two 2-sigma
    // tests reject a stationary series now and then), and never much later.
    let mut at_zero = 0;
    let mut within3 = 0;
    let mut latest = 0.0f64;
    for seed in 100..300 {
        let s = series("s_over_d", 30, 250.0, seed, |_| 4.5, 0.2);
        let ts = detect_steady(&[s], &SteadyOptions::default())
            .unwrap()
            .start_time()
            .expect("a constant series is steady");
        if ts == 0.0 {
            at_zero += 1;
        }
        if ts <= 3.0 * 250.0 {
            within3 += 1;
        }
        latest = latest.max(ts);
    }
    eprintln!(
        "steady: constant + noise: start 0 in {at_zero}/200 seeds, within 3 blocks in {within3}/200, latest start {latest}"
    );
    assert!(at_zero >= 150, "{at_zero}/200");
    assert!(within3 >= 180, "{within3}/200");
    // Noise-free constant.
    let c = BlockSeries::new("c", vec![0.0, 1.0, 2.0, 3.0, 4.0], vec![2.0; 5]);
    assert_eq!(
        detect_steady(&[c], &SteadyOptions::default())
            .unwrap()
            .start_time(),
        Some(0.0)
    );
}

#[test]
fn steady_drift_is_refused() {
    // A drift of 10 sigma over the run, e.g. a band still widening.
    for seed in 1..=40 {
        let s = series("s_over_d", 30, 100.0, seed, |t| 4.0 + 2.0 * t / 3000.0, 0.2);
        let d = detect_steady(&[s], &SteadyOptions::default()).unwrap();
        match &d.outcome {
            SteadyOutcome::Refused { reason } => {
                assert!(reason.contains("still trending"), "{reason}");
                if seed == 1 {
                    eprintln!("steady: drift refused: {reason}");
                }
            }
            other => panic!("seed {seed}: {other:?}\n{}", d.text()),
        }
    }
}

#[test]
fn several_series_take_the_latest_start_and_record_the_numbers() {
    let force = series("wall_shear_force", 40, 100.0, 3, |_| 0.8, 0.01);
    let width = series(
        "s_over_d",
        40,
        100.0,
        4,
        |t| 4.0 + 2.0 * (-t / 300.0).exp(),
        0.1,
    );
    let d = detect_steady(&[force, width], &SteadyOptions::default()).unwrap();
    let f = &d.series[0];
    let w = &d.series[1];
    let t = d.start_time().unwrap();
    assert_eq!(t, w.start_time.unwrap().max(f.start_time.unwrap()));
    assert!(w.start_time.unwrap() > f.start_time.unwrap());
    let text = d.text();
    eprintln!("steady: combined decision: {}", d.summary());
    assert!(text.contains("series `wall_shear_force`") && text.contains("series `s_over_d`"));
    assert!(text.contains("slope =") && text.contains("decision: steady from t ="));
    // Every tested window is in the record with its numbers.
    assert_eq!(w.tests.len(), w.start_block.unwrap() + 1);
    assert!(w
        .tests
        .iter()
        .rev()
        .skip(1)
        .all(|x| !(x.trend_ok && x.level_ok)));
    // The decision serialises for metrics.json.
    let json = serde_json::to_string(&d).unwrap();
    assert!(json.contains("\"status\":\"steady\""));
}

#[test]
fn short_series_and_bad_input() {
    let s = BlockSeries::new("s", vec![0.0, 1.0], vec![1.0, 1.1]);
    let d = detect_steady(&[s], &SteadyOptions::default()).unwrap();
    assert!(!d.is_steady());
    assert!(
        d.summary().contains("only 2 finite blocks"),
        "{}",
        d.summary()
    );
    let bad = BlockSeries::new("s", vec![0.0, 1.0], vec![1.0]);
    assert_eq!(
        detect_steady(&[bad], &SteadyOptions::default()),
        Err(SteadyError::Length("s".into()))
    );
    let back = BlockSeries::new("s", vec![0.0, 2.0, 1.0], vec![1.0, 1.0, 1.0]);
    assert_eq!(
        detect_steady(&[back], &SteadyOptions::default()),
        Err(SteadyError::Times("s".into()))
    );
    assert_eq!(
        detect_steady(&[], &SteadyOptions::default()),
        Err(SteadyError::Empty)
    );
    // NaN blocks (e.g. a block without a band) are skipped.
    let mut s = series("s", 20, 1.0, 9, |_| 3.0, 0.1);
    s.values[4] = f64::NAN;
    let d = detect_steady(&[s], &SteadyOptions::default()).unwrap();
    assert_eq!(d.series[0].n_blocks, 19);
}
