//! The SLURM path end to end through a fake `sbatch` placed first on PATH: it records
//! its arguments and runs every array task locally with SLURM_ARRAY_TASK_ID set.
//!
//! This file holds a single test because it changes the process's PATH.

#![cfg(unix)]

use std::fs;
use std::os::unix::fs::PermissionsExt;
use std::path::PathBuf;

use granum_study::scheduler::{Batch, PointCommand, RunReport, Scheduler, Slurm, POINT_LOG};

const FAKE_SBATCH: &str = r#"#!/bin/sh
# Fake sbatch: record the arguments, then run each array task of the script locally.
here=$(dirname "$0")
printf '%s\n' "$@" > "$here/sbatch.args"
script=""
for a in "$@"; do script="$a"; done
last=$(sed -n 's/^#SBATCH --array=0-\([0-9][0-9]*\)$/\1/p' "$script")
[ -n "$last" ] || { echo "no --array line" >&2; exit 3; }
i=0
while [ "$i" -le "$last" ]; do
  SLURM_ARRAY_TASK_ID=$i SLURM_ARRAY_JOB_ID=4242 SLURM_CPUS_PER_TASK=2 bash "$script" || echo "task $i failed" >> "$here/failures"
  i=$((i + 1))
done
echo "4242;testcluster"
"#;

#[test]
fn fake_sbatch_runs_every_array_task() {
    let tmp = tempfile::tempdir().unwrap();
    let bin = tmp.path().join("bin");
    fs::create_dir(&bin).unwrap();
    let sbatch = bin.join("sbatch");
    fs::write(&sbatch, FAKE_SBATCH).unwrap();
    fs::set_permissions(&sbatch, fs::Permissions::from_mode(0o755)).unwrap();
    let old = std::env::var_os("PATH").unwrap_or_default();
    let mut dirs = vec![bin.clone()];
    dirs.extend(std::env::split_paths(&old));
    std::env::set_var("PATH", std::env::join_paths(dirs).unwrap());

    let study = tmp.path().join("study dir"); // a space in the path, on purpose
    let points: Vec<PathBuf> = [
        "ms0_mr0_mt0",
        "ms1_mr0_mt0",
        "ms0.5_mr1_mt0",
        "ms0.5_mr0_mt1",
    ]
    .iter()
    .map(|d| study.join(d))
    .collect();
    for p in &points {
        fs::create_dir_all(p).unwrap();
    }
    // The point command: writes its directory name and the task's thread setting.
    let cmd = PointCommand::new(
        "/bin/sh",
        [
            "-c",
            r#"echo "$(basename "$1") $RAYON_NUM_THREADS" > "$1/result.txt""#,
            "sh",
            "{dir}",
        ],
    );
    let slurm = Slurm {
        partition: Some("short".into()),
        time_limit: "00:10:00".into(),
        cpus_per_task: 2,
        ranks: 1,
        srun_mpi: "pmix".into(),
        mem: "1G".into(),
        account: None,
        collect: None,
    };
    let report = slurm
        .run(&Batch::new(&study, points.clone(), cmd), &mut |_| {})
        .unwrap();
    std::env::set_var("PATH", old);

    let RunReport::Submitted {
        job_id,
        script,
        n_tasks,
        ..
    } = report
    else {
        panic!("{report:?}");
    };
    assert_eq!(job_id, "4242");
    assert_eq!(n_tasks, 4);
    let args = fs::read_to_string(bin.join("sbatch.args")).unwrap();
    assert_eq!(args, format!("--parsable\n{}\n", script.display()));
    assert!(
        !bin.join("failures").exists(),
        "{}",
        fs::read_to_string(bin.join("failures")).unwrap_or_default()
    );
    for p in &points {
        let got = fs::read_to_string(p.join("result.txt")).unwrap();
        let name = p.file_name().unwrap().to_str().unwrap();
        assert_eq!(
            got,
            format!("{name} 2\n"),
            "each task ran its own point once"
        );
        let log = fs::read_to_string(p.join(POINT_LOG)).unwrap();
        assert!(
            log.contains("slurm task") && log.contains("job 4242"),
            "{log}"
        );
    }
    eprintln!("fake sbatch: job 4242, 4 tasks, all 4 points produced result.txt; args {args:?}");
}
