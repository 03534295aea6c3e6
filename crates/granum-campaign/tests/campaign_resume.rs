//! Resume logic (a point is done when its products exist) and `study.csv`.

use std::fs;

mod common;

use granum_analysis::Metrics;
use granum_campaign::{
    collect_rows, is_done, read_csv, rows_from_csv, rows_to_csv, write_csv,
    write_metrics_and_mark_done, Campaign, CampaignError, Coef, NamedPoint, Plan, PointParams,
    Preset, StudyRow, DONE_MARKER, METRICS_FILE, PARAMS_FILE,
};

fn metrics(width: f64) -> Metrics {
    let mut m = common::metrics(width);
    m.wall_time_s = Some(42.0);
    m
}

#[test]
fn an_interrupted_study_resumes_without_rerunning() {
    let tmp = tempfile::tempdir().unwrap();
    let root = tmp.path();
    let plan = Plan::new(Preset::Quick);
    let dirs = plan.write_point_dirs(root).unwrap();
    assert_eq!(dirs.len(), 15);
    for d in &dirs {
        let p = PointParams::read(d).unwrap();
        assert_eq!(p.dir, d.file_name().unwrap().to_str().unwrap());
    }
    assert_eq!(plan.pending(root).len(), 15);

    // "Run" the first four points, then simulate a kill in three different states.
    let order: Vec<_> = plan.run_order().to_vec();
    for d in &order[..4] {
        write_metrics_and_mark_done(&plan.point_dir(root, d), &metrics(3.0)).unwrap();
    }
    let d4 = plan.point_dir(root, &order[4]);
    fs::write(d4.join(METRICS_FILE), "{\"truncated\": ").unwrap(); // killed while writing
    fs::write(d4.join(DONE_MARKER), "done\n").unwrap();
    let d5 = plan.point_dir(root, &order[5]);
    fs::write(
        d5.join(METRICS_FILE),
        serde_json::to_string(&metrics(3.0)).unwrap(),
    )
    .unwrap(); // no marker
    let d6 = plan.point_dir(root, &order[6]);
    fs::write(d6.join(DONE_MARKER), "done\n").unwrap(); // marker without metrics

    for d in &order[..4] {
        assert!(is_done(&plan.point_dir(root, d)));
    }
    for d in [&d4, &d5, &d6] {
        assert!(!is_done(d), "{}", d.display());
    }
    let pending: Vec<String> = plan.pending(root).iter().map(|d| d.dir_name()).collect();
    let want: Vec<String> = order[4..].iter().map(|d| d.dir_name()).collect();
    assert_eq!(
        pending, want,
        "pending keeps the run order and skips the done points"
    );

    // Rewriting the directories (a restart) leaves the products alone.
    let before = fs::read_to_string(plan.point_dir(root, &order[0]).join(METRICS_FILE)).unwrap();
    plan.write_point_dirs(root).unwrap();
    let after = fs::read_to_string(plan.point_dir(root, &order[0]).join(METRICS_FILE)).unwrap();
    assert_eq!(before, after);
    assert!(plan.point_dir(root, &order[0]).join(PARAMS_FILE).is_file());
    assert_eq!(plan.pending(root).len(), 11);

    // Collected rows: every named point; the shared point fills all four of its names.
    let rows = collect_rows(&plan, root);
    assert_eq!(rows.len(), 18);
    let done_rows = rows.iter().filter(|r| r.is_complete()).count();
    let expect: usize = order[..4].iter().map(|d| d.members.len()).sum();
    assert_eq!(done_rows, expect);
    let b0 = rows.iter().find(|r| r.name == "B_0").unwrap();
    assert!(b0.is_complete(), "B_0 shares the first (done) run");
    assert_eq!(b0.wall_time_s, Some(42.0));
    assert!(b0.s_over_d_err.is_some());
    eprintln!(
        "resume: 4 of 15 runs done ({done_rows} of 18 rows complete); pending {}",
        plan.pending(root).len()
    );
}

#[test]
fn study_csv_round_trip() {
    let plan = Plan::new(Preset::Smoke);
    let m = metrics(3.0);
    let mut rows: Vec<StudyRow> = plan
        .named
        .iter()
        .map(|p| StudyRow::new(p, Some(&m)))
        .collect();
    rows[1] = StudyRow::new(&plan.named[1], None); // unfinished point: empty cells
    rows[2].t_steady = Some(1000.0);
    let text = rows_to_csv(&rows);
    eprintln!("{text}");
    let first = text.lines().next().unwrap();
    assert!(
        first.starts_with(
            "name,campaign,value,mu_s,mu_r,mu_t,s_over_d,s_over_d_err,peak_sqrtK2_over_p,peak_sqrtK2_over_p_err,"
        ),
        "{first}"
    );
    assert!(
        first.ends_with(",wall_time_s,steady_by,x_peak_beds,t_steady_beds"),
        "{first}"
    );
    let empty = ",".repeat(first.matches(',').count() - 5);
    assert!(
        text.contains(&format!("\nA_0.5,A,0.5,0.5,0,0{empty}\n")),
        "{text}"
    );
    let back = rows_from_csv(&text, "<test>").unwrap();
    assert_eq!(back, rows, "floats round-trip exactly");
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("study.csv");
    write_csv(&path, &rows).unwrap();
    assert_eq!(read_csv(&path).unwrap(), rows);
    let b1 = back.iter().find(|r| r.name == "B_1").unwrap();
    assert_eq!((b1.campaign, b1.value), (Campaign::B, Coef::from_int(1)));
    assert_eq!(b1.mu_s.to_string(), "0.5");
}

#[test]
fn malformed_csv_is_reported_with_its_line() {
    let good = rows_to_csv(&[StudyRow::new(&NamedPoint::parse("C_1").unwrap(), None)]);
    let bad_header = good.replacen("name", "nom", 1);
    assert!(matches!(
        rows_from_csv(&bad_header, "x"),
        Err(CampaignError::Csv { line: 1, .. })
    ));
    let rest = ",".repeat(good.lines().next().unwrap().matches(',').count() - 6);
    let bad_num = good.trim_end().to_string() + &format!("\nC_0.5,C,0.5,0.5,0,0.5,abc{rest}\n");
    match rows_from_csv(&bad_num, "study.csv") {
        Err(e @ CampaignError::Csv { line: 3, .. }) => {
            assert!(e.to_string().contains("s_over_d: `abc`"), "{e}");
        }
        other => panic!("{other:?}"),
    }
    let short = good.trim_end().to_string() + "\nC_0.5,C\n";
    assert!(matches!(
        rows_from_csv(&short, "x"),
        Err(CampaignError::Csv { line: 3, .. })
    ));
    let campaign = good.trim_end().to_string() + &format!("\nZ_0.5,Z,0.5,0.5,0,0.5,{rest}\n");
    assert!(matches!(
        rows_from_csv(&campaign, "x"),
        Err(CampaignError::Csv { line: 3, .. })
    ));
}

/// A table written before the later columns existed (the replicas' aligned
/// spreads and the per-bed lists) reads as the same rows with those empty;
/// a column of the first header that is missing, or one given twice, is
/// refused by name.
#[test]
fn older_csv_without_the_later_columns_reads() {
    let mut rows: Vec<StudyRow> = ["A_0", "C_1"]
        .iter()
        .map(|n| StudyRow::new(&NamedPoint::parse(n).unwrap(), None))
        .collect();
    rows[0].s_over_d = Some(5.066910768571666);
    rows[0].x_skew_peak = Some(3.9);
    rows[1].t_steady = Some(1250.0);
    rows[1].steady_by = "wall_shear_force".into();
    let text = rows_to_csv(&rows);
    // drop the later columns, as an older writer had them
    let later = [
        "s_aligned_replica_sd",
        "peak_aligned_replica_sd",
        "x_peak_beds",
        "t_steady_beds",
    ];
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let keep: Vec<usize> = (0..header.len())
        .filter(|&k| !later.contains(&header[k]))
        .collect();
    assert_eq!(keep.len(), header.len() - later.len(), "{header:?}");
    let old: String = text
        .lines()
        .map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            keep.iter().map(|&k| cells[k]).collect::<Vec<_>>().join(",") + "\n"
        })
        .collect();
    assert!(!old.contains("x_peak_beds"), "{old}");
    assert_eq!(rows_from_csv(&old, "old.csv").unwrap(), rows);

    let no_p = old.replacen(",p,", ",", 1);
    match rows_from_csv(&no_p, "old.csv") {
        Err(e @ CampaignError::Csv { line: 1, .. }) => {
            assert!(e.to_string().contains("missing column(s) `p`"), "{e}")
        }
        other => panic!("{other:?}"),
    }
    let twice = old.replacen(",p,", ",p,p,", 1);
    match rows_from_csv(&twice, "old.csv") {
        Err(e @ CampaignError::Csv { line: 1, .. }) => {
            assert!(e.to_string().contains("column `p` given twice"), "{e}")
        }
        other => panic!("{other:?}"),
    }
}

/// Every committed results table reads, whatever version wrote it, one row
/// per line, and writes back to a table that reads as the same rows.
#[test]
fn committed_tables_read() {
    let results = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/results");
    let mut seen = 0;
    for entry in std::fs::read_dir(&results).unwrap() {
        let path = entry.unwrap().path().join("study.csv");
        if !path.exists() {
            continue;
        }
        let rows = read_csv(&path).unwrap_or_else(|e| panic!("{e}"));
        let text = std::fs::read_to_string(&path).unwrap();
        let lines = text.lines().filter(|l| !l.trim().is_empty()).count();
        assert_eq!(rows.len(), lines - 1, "{}", path.display());
        assert!(
            rows.iter().any(|r| r.s_over_d.is_some()),
            "{}",
            path.display()
        );
        assert_eq!(rows_from_csv(&rows_to_csv(&rows), "<again>").unwrap(), rows);
        seen += 1;
    }
    assert!(
        seen >= 2,
        "tables found under {}: {seen}",
        results.display()
    );
}
