//! The SLURM job-array script and list file, and the hand-submission fallback.

use std::ffi::OsStr;
use std::fs;
use std::path::PathBuf;

use granum_study::scheduler::{Batch, PointCommand, RunReport, SchedulerError, Slurm};

fn slurm() -> Slurm {
    Slurm {
        partition: Some("compute".into()),
        time_limit: "1-12:00:00".into(),
        cpus_per_task: 4,
        ranks: 1,
        srun_mpi: "pmix".into(),
        mem: "8G".into(),
        account: Some("proj42".into()),
        collect: None,
    }
}

#[test]
fn a_point_on_several_ranks_is_an_n_task_job_started_by_srun() {
    let tmp = tempfile::tempdir().unwrap();
    let b = batch(tmp.path(), 3);
    let s = Slurm {
        ranks: 4,
        cpus_per_task: 2,
        ..slurm()
    };
    let (script, _) = s.write_files(&b).unwrap();
    let text = fs::read_to_string(&script).unwrap();
    for line in ["#SBATCH --ntasks=4", "#SBATCH --cpus-per-task=2"] {
        assert!(text.lines().any(|l| l == line), "missing `{line}`:\n{text}");
    }
    assert!(
        text.contains(
            "srun --mpi=pmix --ntasks=4 --cpus-per-task=2 --kill-on-bad-exit=1 /opt/granum/bin/granum run-point \"$POINT_DIR\" >>"
        ),
        "{text}"
    );
    // one rank: no srun, one task
    let (script, _) = slurm().write_files(&b).unwrap();
    let text = fs::read_to_string(&script).unwrap();
    assert!(!text.contains("srun"), "{text}");
    for bad in [
        Slurm {
            ranks: 0,
            ..slurm()
        },
        Slurm {
            srun_mpi: "pm ix".into(),
            ..slurm()
        },
    ] {
        assert!(matches!(
            bad.write_files(&b),
            Err(SchedulerError::Option(_))
        ));
    }
}

fn batch(root: &std::path::Path, n: usize) -> Batch {
    let points: Vec<PathBuf> = (0..n)
        .map(|i| root.join(format!("ms0.{i}_mr0_mt0")))
        .collect();
    for p in &points {
        fs::create_dir_all(p).unwrap();
    }
    Batch::new(
        root,
        points,
        PointCommand::new("/opt/granum/bin/granum", ["run-point", "{dir}"]),
    )
}

#[test]
fn script_has_the_array_range_resources_and_list() {
    let tmp = tempfile::tempdir().unwrap();
    let b = batch(tmp.path(), 15);
    let (script, list) = slurm().write_files(&b).unwrap();
    let text = fs::read_to_string(&script).unwrap();
    eprintln!("{text}");
    assert!(text.starts_with("#!/bin/bash\n"));
    for line in [
        "#SBATCH --array=0-14",
        "#SBATCH --time=1-12:00:00",
        "#SBATCH --cpus-per-task=4",
        "#SBATCH --mem=8G",
        "#SBATCH --partition=compute",
        "#SBATCH --account=proj42",
        "#SBATCH --ntasks=1",
    ] {
        assert!(text.lines().any(|l| l == line), "missing `{line}`");
    }
    let list_abs = list.to_str().unwrap();
    assert!(
        text.contains(&format!("LIST={list_abs}")),
        "the script reads the generated list"
    );
    assert!(text.contains("$((TASK + 1))p"), "task k reads line k + 1");
    assert!(text.contains("/opt/granum/bin/granum run-point \"$POINT_DIR\" >>"));
    // The list: one absolute point directory per line, in batch order.
    let lines: Vec<String> = fs::read_to_string(&list)
        .unwrap()
        .lines()
        .map(String::from)
        .collect();
    assert_eq!(lines.len(), 15);
    for (l, p) in lines.iter().zip(&b.points) {
        assert_eq!(PathBuf::from(l), std::path::absolute(p).unwrap());
    }
    assert!(script.ends_with("slurm/array.sh") && list.ends_with("slurm/points.txt"));
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        assert_ne!(
            fs::metadata(&script).unwrap().permissions().mode() & 0o111,
            0
        );
    }
}

#[test]
fn optional_directives_and_quoting() {
    let tmp = tempfile::tempdir().unwrap();
    let s = Slurm {
        partition: None,
        account: None,
        ..slurm()
    };
    let cmd = PointCommand::new(
        "/path with space/granum",
        ["run-point", "--log={dir}/x.log", "it's"],
    );
    let list = tmp.path().join("points.txt");
    let text = s.script(3, &list, tmp.path(), &cmd).unwrap();
    assert!(text.contains("#SBATCH --array=0-2"));
    assert!(!text.contains("--partition") && !text.contains("--account"));
    assert!(
        text.contains(
            r#"'/path with space/granum' run-point '--log='"$POINT_DIR"'/x.log' 'it'\''s'"#
        ),
        "{text}"
    );
    // Without a placeholder the directory is appended.
    let plain = PointCommand::new("granum", ["run-point"]);
    assert_eq!(
        plain.shell_line(std::path::Path::new("/a b")).unwrap(),
        "granum run-point '/a b'"
    );
    assert_eq!(
        plain.args_for(std::path::Path::new("/x")),
        vec![std::ffi::OsString::from("run-point"), "/x".into()]
    );
}

#[test]
fn bad_options_are_errors() {
    let tmp = tempfile::tempdir().unwrap();
    let b = batch(tmp.path(), 2);
    for s in [
        Slurm {
            time_limit: "".into(),
            ..slurm()
        },
        Slurm {
            mem: "8 G".into(),
            ..slurm()
        },
        Slurm {
            cpus_per_task: 0,
            ..slurm()
        },
        Slurm {
            partition: Some("a#b".into()),
            ..slurm()
        },
    ] {
        assert!(
            matches!(s.write_files(&b), Err(SchedulerError::Option(_))),
            "{s:?}"
        );
    }
    let empty = Batch::new(tmp.path(), vec![], b.command.clone());
    assert!(matches!(
        slurm().write_files(&empty),
        Err(SchedulerError::NoPoints)
    ));
}

#[test]
fn without_sbatch_the_report_says_how_to_submit() {
    let tmp = tempfile::tempdir().unwrap();
    let b = batch(tmp.path(), 4);
    let nothing = tempfile::tempdir().unwrap();
    let r = slurm()
        .run_with_search_path(&b, nothing.path().as_os_str())
        .unwrap();
    match r {
        RunReport::Manual {
            script,
            list,
            n_tasks,
            instructions,
        } => {
            eprintln!("{instructions}");
            assert_eq!(n_tasks, 4);
            let script = script.unwrap();
            assert!(script.is_file() && list.unwrap().is_file());
            assert!(instructions.contains(&format!("sbatch {}", script.display())));
            assert!(instructions.contains("granum study --collect"));
        }
        other => panic!("{other:?}"),
    }
    assert!(granum_study::scheduler::find_in_path("sbatch", OsStr::new("")).is_none());
}
