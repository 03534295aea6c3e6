//! The local scheduler: every point exactly once, at most `jobs` at once, exit
//! statuses collected, one progress line per finished point.

#![cfg(unix)]

use std::collections::HashMap;
use std::fs;
use std::path::PathBuf;

use granum_study::scheduler::{
    Batch, Local, PointCommand, PointStatus, RunReport, Scheduler, SchedulerError, POINT_LOG,
};

fn dirs(root: &std::path::Path, n: usize) -> Vec<PathBuf> {
    (0..n)
        .map(|i| {
            let d = root.join(format!("p{i}"));
            fs::create_dir_all(&d).unwrap();
            d
        })
        .collect()
}

#[test]
fn two_jobs_run_every_point_exactly_once() {
    let tmp = tempfile::tempdir().unwrap();
    let root = tmp.path();
    let points = dirs(root, 7);
    let running = root.join("running");
    fs::create_dir(&running).unwrap();
    let ledger = root.join("ledger.txt");
    // Each run: register in `running`, record how many are registered, sleep, append
    // its name to the ledger, deregister.
    let script = format!(
        r#"d="$1"; n=$(basename "$d"); touch "{r}/$n"; c=$(ls "{r}" | wc -l); echo "$c" > "$d/concurrency"; sleep 0.2; echo "$n" >> "{l}"; echo ran > "$d/out"; rm "{r}/$n""#,
        r = running.display(),
        l = ledger.display()
    );
    let cmd = PointCommand::new("/bin/sh", ["-c", script.as_str(), "sh", "{dir}"]);
    let mut lines = Vec::new();
    let report = Local { jobs: 2 }
        .run(&Batch::new(root, points.clone(), cmd), &mut |p| {
            lines.push(p.line())
        })
        .unwrap();
    let RunReport::Completed { outcomes } = report else {
        panic!("{report:?}")
    };
    assert_eq!(outcomes.len(), 7);
    for (o, p) in outcomes.iter().zip(&points) {
        assert_eq!(&o.dir, p, "outcomes in batch order");
        assert!(o.succeeded(), "{o:?}");
        assert!(p.join("out").is_file());
    }
    let mut count: HashMap<String, usize> = HashMap::new();
    for l in fs::read_to_string(&ledger).unwrap().lines() {
        *count.entry(l.to_string()).or_default() += 1;
    }
    assert_eq!(count.len(), 7);
    assert!(count.values().all(|&c| c == 1), "{count:?}");
    let max_conc = points
        .iter()
        .map(|p| {
            fs::read_to_string(p.join("concurrency"))
                .unwrap()
                .trim()
                .parse::<usize>()
                .unwrap()
        })
        .max()
        .unwrap();
    assert!(max_conc <= 2, "at most 2 at once, saw {max_conc}");
    assert_eq!(lines.len(), 7);
    assert!(lines[6].starts_with("[7/7] "), "{}", lines[6]);
    assert!(lines.iter().all(|l| l.contains(" ok in ")));
    eprintln!(
        "local: 7 points, jobs = 2, max concurrency seen {max_conc}; last line `{}`",
        lines[6]
    );
}

#[test]
fn failures_and_unstartable_commands_are_outcomes() {
    let tmp = tempfile::tempdir().unwrap();
    let points = dirs(tmp.path(), 3);
    let cmd = PointCommand::new(
        "/bin/sh",
        [
            "-c",
            r#"case "$1" in *p1) echo boom >&2; exit 3;; esac; echo fine"#,
            "sh",
            "{dir}",
        ],
    );
    let mut lines = Vec::new();
    let RunReport::Completed { outcomes } = (Local { jobs: 3 })
        .run(&Batch::new(tmp.path(), points.clone(), cmd), &mut |p| {
            lines.push(p.line())
        })
        .unwrap()
    else {
        panic!()
    };
    assert!(outcomes[0].succeeded() && outcomes[2].succeeded());
    assert_eq!(outcomes[1].status, PointStatus::Failed { code: Some(3) });
    let log = fs::read_to_string(points[1].join(POINT_LOG)).unwrap();
    assert!(log.contains("boom"), "{log}");
    assert!(fs::read_to_string(points[0].join(POINT_LOG))
        .unwrap()
        .contains("fine"));
    assert!(
        lines
            .iter()
            .any(|l| l.contains("p1 FAILED (exit 3)") && l.contains(POINT_LOG)),
        "{lines:?}"
    );

    let missing = PointCommand::new("/nonexistent/granum", ["run-point", "{dir}"]);
    let RunReport::Completed { outcomes } = (Local { jobs: 1 })
        .run(
            &Batch::new(tmp.path(), points[..1].to_vec(), missing),
            &mut |_| {},
        )
        .unwrap()
    else {
        panic!()
    };
    assert!(matches!(outcomes[0].status, PointStatus::NotStarted { .. }));

    let none = Batch::new(
        tmp.path(),
        vec![],
        PointCommand::new("true", Vec::<String>::new()),
    );
    assert!(matches!(
        Local { jobs: 2 }.run(&none, &mut |_| {}),
        Err(SchedulerError::NoPoints)
    ));
    let b = Batch::new(
        tmp.path(),
        points,
        PointCommand::new("true", Vec::<String>::new()),
    );
    assert!(matches!(
        Local { jobs: 0 }.run(&b, &mut |_| {}),
        Err(SchedulerError::Option(_))
    ));
}
