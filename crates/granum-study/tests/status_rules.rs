//! `study_status` decides each point's state by its rules, with a queue that answers
//! from a table (no SLURM needed): done from products, running from a held lock,
//! queued / running / failed from the queue, failed from a log, else not started.

use std::collections::BTreeMap;
use std::fs;

use granum_campaign::{Plan, Preset};
use granum_study::lock::{host_name, DirLock};
use granum_study::slurm_queue::{QueueError, TaskState};
use granum_study::status::{study_status, Queue, State, POINT_LOCK};
use granum_study::study_record::{StudyRecord, Submission};

struct Table(BTreeMap<usize, TaskState>);

impl Queue for Table {
    fn tasks(&self, job: &str) -> Result<BTreeMap<usize, TaskState>, QueueError> {
        if job == "7" {
            Ok(self.0.clone())
        } else {
            Err(QueueError::Unknown {
                job: job.into(),
                detail: "gone".into(),
            })
        }
    }
}

fn task(task: usize, state: &str, reason: Option<&str>, exit: &str) -> TaskState {
    TaskState {
        array_job: "7".into(),
        task,
        state: state.into(),
        reason: reason.map(str::to_string),
        exit_code: Some(exit.into()),
        run_time_s: Some(40),
    }
}

#[test]
fn each_rule_decides_a_state() {
    let tmp = tempfile::tempdir().unwrap();
    let study = tmp.path();
    let plan = Plan::new(Preset::Smoke);
    plan.write_point_dirs(study).unwrap();
    let all: Vec<String> = plan.run_order().iter().map(|d| d.dir_name()).collect();
    assert_eq!(all.len(), 5);
    // a study of four of the smoke points
    let dirs = all[..4].to_vec();
    let mut rec = StudyRecord::new("smoke");
    rec.select(&dirs);
    rec.submissions.push(Submission {
        scheduler: "slurm".into(),
        array_job: "7".into(),
        collect_job: Some("8".into()),
        points: dirs[1..].to_vec(),
        submitted_unix: 0,
        cpus_per_task: 1,
        ranks: 1,
        mem: "256M".into(),
        time_limit: "00:10:00".into(),
        speed: Some(1e6),
    });
    // point 0: not in any submission, run here: this process holds its lock
    let lock = DirLock::point(&study.join(&dirs[0])).unwrap();
    // point 3 (task 2): failed in the queue, with an error in its log
    fs::write(
        study.join(&dirs[3]).join("point.log"),
        "=== slurm task 2 ===\nerror: point x: checkpoint.bin: damaged\n",
    )
    .unwrap();
    let q = Table(BTreeMap::from([
        (0, task(0, "PENDING", Some("Resources"), "0:0")),
        (1, task(1, "RUNNING", None, "0:0")),
        (2, task(2, "FAILED", Some("NonZeroExitCode"), "1:0")),
    ]));
    let scn = granum_io::scenario::Preset::Smoke.scenario();
    let st = study_status(study, &rec, &plan, &scn, &q);
    let states: Vec<State> = st.points.iter().map(|p| p.state).collect();
    assert_eq!(
        states,
        [State::Running, State::Queued, State::Running, State::Failed]
    );
    assert_eq!(
        st.points[0].detail,
        format!("process {} on host {}", std::process::id(), host_name())
    );
    assert!(st.points[0].elapsed_s.is_some_and(|e| e >= 0.0));
    assert_eq!(st.points[1].detail, "pending (Resources)");
    assert_eq!(st.points[2].elapsed_s, Some(40.0));
    assert!(st.points[3].detail.contains("exit 1:0"));
    assert!(st.points[3].detail.contains("checkpoint.bin: damaged"));
    assert!(st.points[3].log.is_some());
    assert!(!st.all_done());
    assert!(st
        .summary
        .starts_with("4 points: 0 done, 2 running, 1 queued, 1 failed, 0 not started"));
    assert!(st.remaining_s.is_some_and(|r| r > 0.0));

    // released, the lock says nothing runs the point any more
    drop(lock);
    let st = study_status(study, &rec, &plan, &scn, &q);
    assert_eq!(st.points[0].state, State::NotStarted);

    // a lock file left behind by a process that ended (no OS lock on it) does not
    // count as running, whatever it names; the queue that has forgotten the array
    // leaves an unattempted point not started
    fs::write(
        study.join(&dirs[0]).join(POINT_LOCK),
        format!("{}\n{}\n", std::process::id(), host_name()),
    )
    .unwrap();
    let mut rec2 = rec.clone();
    rec2.submissions[0].array_job = "9".into();
    let st = study_status(study, &rec2, &plan, &scn, &q);
    assert_eq!(st.points[0].state, State::NotStarted);
    assert_eq!(st.points[1].state, State::NotStarted);
    assert!(st.points[1].detail.contains("does not answer"));
    assert_eq!(
        st.points[3].state,
        State::Failed,
        "attempted, nothing runs it"
    );
    assert_eq!(st.queue_errors.len(), 1);
    let text = st.to_text();
    assert!(
        text.contains("not started") && text.contains("log: "),
        "{text}"
    );
    let json = serde_json::to_value(&st).unwrap();
    assert_eq!(json["counts"]["failed"], 1);
    assert_eq!(json["points"][3]["state"], "failed");
}
