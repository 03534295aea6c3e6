//! `granum cg` on another code's output: the same frame given as a LAMMPS
//! dump pair and as plain CSV files gives the same fields, byte for byte, and
//! bad input is refused with the file, frame and line named.

use std::path::{Path, PathBuf};
use std::process::Command;

fn granum() -> Command {
    Command::new(env!("CARGO_BIN_EXE_granum"))
}

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../granum-ingest/tests/data")
        .join(name)
}

/// Runs `granum cg` with `args`; returns (success, stderr).
fn cg(args: &[&str]) -> (bool, String) {
    let out = granum().arg("cg").args(args).output().expect("granum runs");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn lammps_dump_and_plain_csv_give_the_same_fields() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("lammps"), dir.path().join("plain"));
    // the plain files use the default column names; only time and the
    // fixed type need saying
    let plain_map = dir.path().join("plain.toml");
    std::fs::write(
        &plain_map,
        "[time]\ndt = 0.001\n\n[particles]\nfixed_types = [2]\n",
    )
    .unwrap();
    let common = [
        "--window", "1", "1", "--grid", "11", "9", "--blocks", "1", "--region", "0", "10", "0", "8",
    ];
    let atoms = data("small.atoms");
    let contacts = data("small.contacts");
    let map = data("small.toml");
    let mut args: Vec<&str> = vec![
        "--lammps",
        atoms.to_str().unwrap(),
        contacts.to_str().unwrap(),
        "--mapping",
        map.to_str().unwrap(),
        "--out",
        a.to_str().unwrap(),
    ];
    args.extend(common);
    let (ok, err) = cg(&args);
    assert!(ok, "{err}");
    assert!(err.contains("coarse-grained 1 of 2 frames"), "{err}");
    assert!(err.contains("11 x 9 grid"), "{err}");
    let pdir = data("plain");
    let mut args: Vec<&str> = vec![
        "--plain",
        pdir.to_str().unwrap(),
        "--mapping",
        plain_map.to_str().unwrap(),
        "--out",
        b.to_str().unwrap(),
    ];
    args.extend(common);
    let (ok, err) = cg(&args);
    assert!(ok, "{err}");
    for f in ["profiles.csv", "fields.vti"] {
        let (x, y) = (
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
        );
        assert!(!x.is_empty());
        assert!(x == y, "{f} differs between the LAMMPS and the plain input");
    }
    // the fields hold the particles: some density on the grid
    let prof = std::fs::read_to_string(a.join("profiles.csv")).unwrap();
    assert!(prof.lines().count() > 2, "{prof}");
}

#[test]
fn bad_foreign_input_is_refused_with_its_location() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    let atoms = data("small.atoms");
    let contacts = data("small.contacts");
    // no mapping: the dump has no ITEM: TIME, so the time per step is missing
    let (ok, err) = cg(&[
        "--lammps",
        atoms.to_str().unwrap(),
        contacts.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!ok);
    assert!(
        err.contains("small.atoms") && err.contains("timestep 1000") && err.contains("line 1"),
        "{err}"
    );
    assert!(err.contains("time.dt"), "{err}");
    // another code's output needs --out
    let (ok, err) = cg(&["--lammps", atoms.to_str().unwrap()]);
    assert!(!ok);
    assert!(err.contains("--out"), "{err}");
    // a truncated dump: the frame announces more atoms than it has
    let short = dir.path().join("short.atoms");
    let text = std::fs::read_to_string(&atoms).unwrap();
    let cut: Vec<&str> = text.lines().collect();
    std::fs::write(&short, cut[..cut.len() - 1].join("\n")).unwrap();
    let map = data("small.toml");
    let (ok, err) = cg(&[
        "--lammps",
        short.to_str().unwrap(),
        "--mapping",
        map.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!ok);
    assert!(err.contains("short.atoms"), "{err}");
}
