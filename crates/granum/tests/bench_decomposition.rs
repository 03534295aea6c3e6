//! `granum bench decomposition` on the reference state: a row per rank
//! count, each rank's share of the particles, its ghosts, and what it
//! refreshes per step (the ghosts the other ranks' lists hold, never more
//! than every ghost).

use std::path::Path;
use std::process::Command;

#[test]
fn the_decomposition_is_counted_for_every_rank_count() {
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../bench/lammps/settled.data");
    let out = Command::new(env!("CARGO_BIN_EXE_granum"))
        .args(["bench", "decomposition", "--lammps-data"])
        .arg(&data)
        .output()
        .expect("granum runs");
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let total: usize = text
        .lines()
        .next()
        .and_then(|l| l.split(": ").nth(1))
        .and_then(|l| l.split_whitespace().next())
        .and_then(|n| n.parse().ok())
        .expect("the first line names the particle count");
    let rows: Vec<Vec<f64>> = text
        .lines()
        .skip(2)
        .map(|l| {
            l.split_whitespace()
                .take(7)
                .map(|x| x.trim_end_matches('%').parse().expect("a number"))
                .collect()
        })
        .collect();
    let ranks: Vec<usize> = rows.iter().map(|r| r[0] as usize).collect();
    assert_eq!(ranks, [2, 4, 8, 16, 32, 64]);
    for r in &rows {
        let (n, owned, ghosts, sent, max_sent) = (r[0], r[1], r[3], r[5], r[6]);
        // owned: the mean share (the imbalance column holds the largest)
        assert!(
            (owned * n - total as f64).abs() <= n,
            "{r:?}: {total} particles"
        );
        assert!(ghosts > 0.0, "{r:?}");
        // each listed ghost's motion is 72 bytes; the lists hold some of
        // the ghosts, not all
        assert!(
            sent > 0.0 && sent <= ghosts * 72.0 && sent <= max_sent,
            "{r:?}"
        );
    }
}
