//! The LAMMPS side of the cross-code test: finding `lmp`, running
//! `bench/lammps/in.cgdump` in the background, the mapping files for its
//! local dump, its own per-atom forces and torques, and the torsion
//! statistics of its last contact frame.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

use granum_ingest::Mapping;

use super::vec3::norm3;

/// The time step of in.cgdump, which granum's own run takes too.
pub const DT: f64 = 0.001;
/// The torsion friction coefficient of in.cgdump's full model.
const MU_T: f64 = 0.5;

pub fn find_lmp() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("GRANUM_LMP") {
        return Some(PathBuf::from(p));
    }
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|d| d.join("lmp"))
        .find(|p| p.is_file())
}

/// One LAMMPS run of in.cgdump, in the background.
pub struct LammpsJob {
    pub model: &'static str,
    pub nsteps: u64,
    pub every: u64,
    child: Option<Child>,
}

impl LammpsJob {
    pub fn file(&self, dir: &Path, ext: &str) -> PathBuf {
        dir.join(format!("{}.{ext}", self.model))
    }
    pub fn done_marker(&self, dir: &Path) -> PathBuf {
        dir.join(format!(
            "{}.done-{}-{}",
            self.model, self.nsteps, self.every
        ))
    }

    pub fn start(
        lmp: &Path,
        dir: &Path,
        model: &'static str,
        nsteps: u64,
        every: u64,
    ) -> LammpsJob {
        let mut job = LammpsJob {
            model,
            nsteps,
            every,
            child: None,
        };
        if job.done_marker(dir).is_file() {
            eprintln!("cross-code: reusing the {model} dumps in {}", dir.display());
            return job;
        }
        let child = Command::new(lmp)
            .current_dir(dir)
            .env("OMP_NUM_THREADS", "1")
            .args(["-in", "in.cgdump", "-screen", "none", "-log"])
            .arg(job.file(dir, "log"))
            .args(["-var", "model", model, "-var", "nsteps"])
            .arg(nsteps.to_string())
            .args(["-var", "every"])
            .arg(every.to_string())
            .args(["-var", "out", model])
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap_or_else(|e| panic!("cannot start {}: {e}", lmp.display()));
        job.child = Some(child);
        job
    }

    pub fn wait(&mut self, dir: &Path) {
        let Some(child) = self.child.take() else {
            return;
        };
        let out = child.wait_with_output().unwrap();
        if !out.status.success() {
            let log = std::fs::read_to_string(self.file(dir, "log")).unwrap_or_default();
            let tail: Vec<&str> = log.lines().rev().take(30).collect();
            panic!(
                "LAMMPS ({} model) failed: {}\nstderr: {}\nlog tail:\n{}",
                self.model,
                out.status,
                String::from_utf8_lossy(&out.stderr),
                tail.into_iter().rev().collect::<Vec<_>>().join("\n")
            );
        }
        std::fs::write(self.done_marker(dir), b"").unwrap();
    }

    /// LAMMPS's loop time (wall) and its CPU share, from its log.
    pub fn timing(&self, dir: &Path) -> (f64, f64) {
        let log = std::fs::read_to_string(self.file(dir, "log")).unwrap_or_default();
        let wall = log
            .lines()
            .find_map(|l| l.strip_prefix("Loop time of "))
            .and_then(|l| l.split_whitespace().next()?.parse().ok())
            .unwrap_or(f64::NAN);
        let cpu = log
            .lines()
            .find(|l| l.contains("% CPU use"))
            .and_then(|l| l.split('%').next()?.trim().parse::<f64>().ok())
            .unwrap_or(f64::NAN);
        (wall, wall * cpu / 100.0)
    }
}

/// The mapping for in.cgdump's local dump (docs/formats.md §3): normal
/// (`fx fy fz`) plus tangential (`p1 p2 p3`) force on the first atom, the
/// rolling pseudo-force (`p5 p6 p7`) and the twisting torque (`p9`).
pub fn mapping(model: &str) -> Mapping {
    let values = if model == "frictionless" {
        r#"["fx", "fy", "fz", "p1", "p2", "p3"]"#
    } else {
        r#"["fx", "fy", "fz", "p1", "p2", "p3", "p5", "p6", "p7", "p9"]"#
    };
    let text = format!(
        "[time]\ndt = {DT}\n[particles]\nfixed_types = [2]\n\
         [contacts.lammps]\nids = \"ids\"\npair = \"pl\"\nvalues = {values}\n"
    );
    Mapping::from_toml_str(&text, Path::new("cross-code mapping")).unwrap()
}

/// The normal force only (`compute pair/local fx fy fz`), as a reader that
/// forgot the tangential columns would see it: the negative control.
pub fn mapping_normal_only() -> Mapping {
    let text = format!(
        "[time]\ndt = {DT}\n[particles]\nfixed_types = [2]\n[contacts]\n\
         id1 = \"c_ids[1]\"\nid2 = \"c_ids[2]\"\n\
         fx = \"c_pl[1]\"\nfy = \"c_pl[2]\"\nfz = \"c_pl[3]\"\n"
    );
    Mapping::from_toml_str(&text, Path::new("normal-only mapping")).unwrap()
}

/// LAMMPS's own per-atom force (gravity included: the dump comes after
/// `fix gravity`) and torque, per frame, sorted by id. Read here without
/// granum-ingest.
pub struct AtomFrame {
    pub step: u64,
    pub ids: Vec<u64>,
    pub force: Vec<[f64; 3]>,
    pub torque: Vec<[f64; 3]>,
}

pub fn lammps_atom_frames(path: &Path) -> Vec<AtomFrame> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let mut out = Vec::new();
    let (mut step, mut n) = (0u64, 0usize);
    while let Some(l) = lines.next() {
        if l.starts_with("ITEM: TIMESTEP") {
            step = lines.next().unwrap().trim().parse().unwrap();
        } else if l.starts_with("ITEM: NUMBER OF ATOMS") {
            n = lines.next().unwrap().trim().parse().unwrap();
        } else if let Some(c) = l.strip_prefix("ITEM: ATOMS ") {
            let cols: Vec<&str> = c.split_whitespace().collect();
            let ix = |name: &str| cols.iter().position(|c| *c == name).unwrap();
            let (id, fx, tqx) = (ix("id"), ix("fx"), ix("tqx"));
            let mut rows: Vec<(u64, [f64; 3], [f64; 3])> = (0..n)
                .map(|_| {
                    let v: Vec<&str> = lines.next().unwrap().split_whitespace().collect();
                    let x = |k: usize| -> f64 { v[k].parse().unwrap() };
                    (
                        v[id].parse().unwrap(),
                        [x(fx), x(fx + 1), x(fx + 2)],
                        [x(tqx), x(tqx + 1), x(tqx + 2)],
                    )
                })
                .collect();
            rows.sort_by_key(|r| r.0);
            out.push(AtomFrame {
                step,
                ids: rows.iter().map(|r| r.0).collect(),
                force: rows.iter().map(|r| r.1).collect(),
                torque: rows.iter().map(|r| r.2).collect(),
            });
        }
    }
    out
}

/// The last frame of a local dump: touching rows, rows with p9 ≠ 0, and
/// those among them with |p9| = μ_t |F_n| to 1e-9 (p9 is the 11th value).
pub fn twist_stats(contacts: &Path) -> (usize, usize, usize) {
    let text = std::fs::read_to_string(contacts).unwrap();
    let at = text.rfind("ITEM: ENTRIES").unwrap();
    let mut lines = text[at..].lines();
    let ncols = lines.next().unwrap().split_whitespace().count() - 2;
    if ncols < 12 {
        return (0, 0, 0);
    }
    let (mut rows, mut nonzero, mut at_limit) = (0, 0, 0);
    for l in lines {
        let v: Vec<f64> = l.split_whitespace().map(|s| s.parse().unwrap()).collect();
        let f_n = norm3([v[2], v[3], v[4]]);
        rows += 1;
        if v[11] != 0.0 {
            nonzero += 1;
            if (v[11].abs() - MU_T * f_n).abs() <= 1e-9 * f_n {
                at_limit += 1;
            }
        }
    }
    (rows, nonzero, at_limit)
}
