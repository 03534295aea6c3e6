//! A point run in several beds: what is averaged over the beds and what is
//! kept per bed (the peak's place, the steady start), and how finding (c)
//! counts a point whose beds disagree on whether the peak is in the band.

use granum_analysis::steady::{detect_steady, BlockSeries, SteadyOptions};
use granum_analysis::Metrics;
use std::path::Path;

mod common;
use granum_campaign::findings::{findings, Measure, Verdict};
use granum_campaign::fit::master_curve_of_rows;
use granum_campaign::{
    collect_rows_replicated, replica_dir, rows_from_csv, rows_to_csv, write_metrics_and_mark_done,
    Plan, Preset,
};

/// Metrics of a bed with its band of half-width `width` at x = 0 and a skew
/// stress of 1 % of p everywhere, the interior peak then put at `x`.
fn bed(width: f64, x: f64, in_band: bool) -> Metrics {
    let mut m = common::metrics(width);
    m.x_at_skew_max_inner = Some(x);
    m.skew_peak_in_band = Some(in_band);
    m.wall_time_s = Some(10.0);
    m
}

/// Two beds of every point of the smoke plan under `root`, `metrics(point
/// directory name, replica)` for each.
fn write_two_beds(root: &Path, plan: &Plan, metrics: impl Fn(&str, u32) -> Metrics) {
    for r in 0..2 {
        let dir = replica_dir(root, r);
        plan.write_point_dirs(&dir).unwrap();
        for p in plan.run_order() {
            let m = metrics(&p.dir_name(), r);
            write_metrics_and_mark_done(&plan.point_dir(&dir, p), &m).unwrap();
        }
    }
}

#[test]
fn a_point_of_two_beds_keeps_each_bed_s_peak_place_and_counts_half_in_the_band() {
    let tmp = tempfile::tempdir().unwrap();
    let root = tmp.path();
    let plan = Plan::new(Preset::Smoke);
    // B_1's beds put their peaks on either side of the cell, one inside
    // the band, one outside; every other point's peak is inside the band in
    // both
    write_two_beds(root, &plan, |name, r| match (name, r) {
        ("ms0.5_mr1_mt0", 0) => bed(3.0, 11.7, false),
        ("ms0.5_mr1_mt0", _) => bed(3.2, -0.6, true),
        _ => bed(3.0 + 0.1 * r as f64, 0.3, true),
    });
    let rows = collect_rows_replicated(&plan, root, 2);
    let b1 = rows.iter().find(|r| r.name == "B_1").unwrap();
    assert_eq!(b1.replicas, Some(2.0));
    // no mean place: x = 5.55 is where neither bed has its peak
    assert_eq!(b1.x_skew_peak, None);
    assert_eq!(b1.x_peak_beds, [Some(11.7), Some(-0.6)]);
    assert_eq!(b1.skew_peak_in_band, Some(0.5));
    let c1 = rows.iter().find(|r| r.name == "C_1").unwrap();
    assert_eq!(c1.skew_peak_in_band, Some(1.0));
    assert_eq!(c1.x_peak_beds, [Some(0.3), Some(0.3)]);
    // the two beds' widths differ: their spread is the replica sd, of the
    // time-averaged and of the centre-aligned width alike
    assert!(c1.s_replica_sd.unwrap() > 0.0, "{c1:?}");
    assert!(c1.s_aligned_replica_sd.unwrap() > 0.0, "{c1:?}");

    // the per-bed lists survive study.csv
    let back = rows_from_csv(&rows_to_csv(&rows), "<test>").unwrap();
    assert_eq!(back, rows);

    // (c): B-F hold B_0 (= C_0, counted once), B_1 (half) and C_1; a split
    // point is neither a yes nor a no
    let mc = master_curve_of_rows(&rows);
    let f = findings(&rows, &mc, Measure::TimeAveraged);
    let c = f.iter().find(|f| f.key == 'c').unwrap();
    assert!(
        c.measured
            .starts_with("2.5 of 3 peaks inside the band (split: B_1 1 of 2 beds)"),
        "{}",
        c.measured
    );
    assert_eq!(c.verdict, Verdict::CannotResolve, "{}", c.measured);

    // with B_1's second bed outside too, the point counts as a no
    let mut no = rows.clone();
    no.iter_mut()
        .filter(|r| r.name == "B_1")
        .for_each(|r| r.skew_peak_in_band = Some(0.0));
    let c = findings(&no, &mc, Measure::TimeAveraged)
        .into_iter()
        .find(|f| f.key == 'c')
        .unwrap();
    assert!(c.measured.starts_with("2 of 3 peaks"), "{}", c.measured);
}

#[test]
fn a_bed_without_the_in_band_flag_counts_as_outside_and_a_bed_without_a_decision_is_marked() {
    let tmp = tempfile::tempdir().unwrap();
    let root = tmp.path();
    let plan = Plan::new(Preset::Smoke);
    write_two_beds(root, &plan, |name, r| {
        let mut m = bed(3.0 + 0.1 * r as f64, 0.3, true);
        if name == "ms0.5_mr1_mt0" && r == 1 {
            // no band edges to place the peak against
            m.skew_peak_in_band = None;
        }
        if name == "ms0.5_mr1_mt0" && r == 0 {
            // a flat series: steady from its first block
            let t: Vec<f64> = (0..8).map(|b| 100.0 * b as f64).collect();
            let v: Vec<f64> = (0..8).map(|b| 4.0 + 0.01 * (b % 2) as f64).collect();
            let s = BlockSeries::new("s_over_d", t, v);
            m.steady = Some(detect_steady(&[s], &SteadyOptions::default()).unwrap());
        }
        m
    });
    let rows = collect_rows_replicated(&plan, root, 2);
    let b1 = rows.iter().find(|r| r.name == "B_1").unwrap();
    // one bed inside, one without the flag: half, not a full yes
    assert_eq!(b1.skew_peak_in_band, Some(0.5));
    // a bed with a decision beside one without: "-" for the latter, so
    // that the cell neither begins nor ends with a blank and study.csv
    // gives it back
    assert_eq!(b1.steady_by, "s_over_d | -");
    assert_eq!(b1.t_steady_beds, [Some(0.0), None]);
    let c1 = rows.iter().find(|r| r.name == "C_1").unwrap();
    assert_eq!(c1.steady_by, "", "no bed has a decision");
    let back = rows_from_csv(&rows_to_csv(&rows), "<test>").unwrap();
    assert_eq!(back, rows);
}
