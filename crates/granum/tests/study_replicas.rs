//! Replicas and the shared bed: each point runs K times with independent
//! seeds, or every point's shear starts from one prepared bed; the table
//! gives replica means with their spread and the report says which design
//! was used.

use std::path::Path;
use std::process::Command;

fn granum() -> Command {
    Command::new(env!("CARGO_BIN_EXE_granum"))
}

fn csv_rows(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    (header, rows)
}

/// `granum study --preset smoke --points B_1,C_1 --replicas 2 EXTRA --out
/// OUT`, which must succeed.
fn study_b1_c1(out: &Path, extra: &[&str]) {
    let o = granum()
        .args([
            "study",
            "--preset",
            "smoke",
            "--points",
            "B_1,C_1",
            "--replicas",
            "2",
        ])
        .args(extra)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn replicas_on_a_shared_bed_give_means_and_spreads() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("study");
    study_b1_c1(&out, &["--shared-bed", "--jobs", "2"]);
    // one bed per replica, each point of each replica shears from it
    for r in [out.clone(), out.join("replica_2")] {
        assert!(r.join("_bed/stage_fill.bin").is_file(), "{}", r.display());
        for p in ["ms0.5_mr1_mt0", "ms0.5_mr0_mt1"] {
            let d = r.join(p);
            assert!(d.join("done").exists(), "{}", d.display());
            let params = std::fs::read_to_string(d.join("params.json")).unwrap();
            assert!(params.contains("../_bed/stage_fill.bin"), "{params}");
            // no walls or fill of its own
            assert!(
                !d.join("stage_walls.bin").exists(),
                "{} made its own walls",
                d.display()
            );
        }
    }
    // the two replicas are independent runs: other seeds, other results
    let digest = |d: &Path| -> String {
        let j: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(d.join("run.json")).unwrap()).unwrap();
        j["state_digest"].as_str().unwrap().to_string()
    };
    let a = digest(&out.join("ms0.5_mr1_mt0"));
    let b = digest(&out.join("replica_2/ms0.5_mr1_mt0"));
    assert_ne!(a, b, "replica 2 repeated replica 1");
    // the table: replica means with their spread
    let (h, rows) = csv_rows(&out.join("study.csv"));
    let col = |n: &str| h.iter().position(|c| c == n).unwrap();
    let b1 = rows.iter().find(|r| r[0] == "B_1").unwrap();
    assert_eq!(b1[col("replicas")], "2");
    let sd: f64 = b1[col("s_replica_sd")].parse().unwrap();
    assert!(sd.is_finite() && sd >= 0.0);
    let mean: f64 = b1[col("s_over_d")].parse().unwrap();
    let s_of = |d: &Path| -> f64 {
        let j: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(d.join("metrics.json")).unwrap())
                .unwrap();
        j["s_over_d"]["value"].as_f64().unwrap()
    };
    let s1 = s_of(&out.join("ms0.5_mr1_mt0"));
    let s2 = s_of(&out.join("replica_2/ms0.5_mr1_mt0"));
    assert!(
        (mean - 0.5 * (s1 + s2)).abs() < 1e-12,
        "{mean} vs {s1}, {s2}"
    );
    assert!((sd - (s1 - s2).abs() / 2f64.sqrt()).abs() < 1e-12);
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        md.contains("2 independent runs per point"),
        "replicas not reported"
    );
    assert!(md.contains("shared: every point's shear starts from one bed"));
    assert!(md.contains("normalised strain rate, run B_1"), "Fig. 3");
    // the erf table has a line per bed, the collapse shows the Fig. 5 runs
    // from their first beds
    let erf_line = |md: &str, name: &str| {
        md.split("\n## ")
            .find(|s| s.starts_with("The band as the split-bottom literature"))
            .expect("erf section")
            .lines()
            .any(|l| l.starts_with(&format!("| {name} |")))
    };
    for name in ["B_1", "B_1 (replica 2)", "C_1", "C_1 (replica 2)"] {
        assert!(erf_line(&md, name), "erf table: no line for {name}");
    }
    assert!(md.contains("Shown: B_1, C_1."), "erf collapse caption");

    // the first bed's block sums lost (as when only metrics were kept):
    // Fig. 3 is drawn from the second bed's
    for p in ["ms0.5_mr1_mt0", "ms0.5_mr0_mt1"] {
        std::fs::remove_file(out.join(p).join("cg_blocks.bin")).unwrap();
    }
    // and the first beds' erf fits lost (as for runs older than the fit):
    // the table has the second beds only, the collapse takes them
    for p in ["ms0.5_mr1_mt0", "ms0.5_mr0_mt1"] {
        let path = out.join(p).join("metrics.json");
        let mut j: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        assert!(j.as_object_mut().unwrap().remove("erf").is_some());
        std::fs::write(&path, serde_json::to_string(&j).unwrap()).unwrap();
    }
    study_b1_c1(&out, &["--collect"]);
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(!erf_line(&md, "B_1") && erf_line(&md, "B_1 (replica 2)"));
    assert!(
        md.contains("Shown: B_1 (replica 2), C_1 (replica 2)."),
        "erf collapse from the second beds"
    );
    assert!(
        md.contains("normalised strain rate, run B_1"),
        "Fig. 3 from the second bed: {}",
        md.lines()
            .filter(|l| l.contains("Fig. 3"))
            .collect::<Vec<_>>()
            .join("\n")
    );
}
