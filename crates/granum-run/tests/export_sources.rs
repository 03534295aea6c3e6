//! Every input format gives granum's own fields: the reference state
//! (bench/lammps/settled.data, full contact law) runs a few steps, its frames
//! are written as a LAMMPS dump, MercuryDPM `.data`/`.fstat` and plain CSV
//! (granum_run::export), read back through granum-ingest and
//! coarse-grained; the fields must equal those of the engine's own samples
//! up to rounding (the numbers are written exactly, so what differs is the
//! readers' geometry: masses from a density, forces from f_n n + f_t t,
//! contact points from positions).

use granum_io::lammps::LammpsData;
use granum_run::bench_ingest::ingest_rates;

#[test]
fn lammps_mercury_and_plain_frames_give_granums_own_fields() {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../bench/lammps/settled.data");
    let data = LammpsData::read(&path).expect("the reference state is in the repository");
    let dir = tempfile::tempdir().unwrap();
    let rates = ingest_rates(&data, 3, 10, 20, 1.0, dir.path()).expect("all sources read");
    let names: Vec<_> = rates.iter().map(|r| r.source).collect();
    assert_eq!(names, ["granum", "lammps", "mercury", "plain"]);
    for r in &rates {
        println!(
            "{}: {} frames, {:.2} frames/s, {} bytes, largest relative difference {:.2e} in {}",
            r.source,
            r.frames,
            r.frames_per_s(),
            r.bytes,
            r.max_rel_diff,
            r.worst_field
        );
        assert_eq!(r.frames, 3, "{}: every frame inside the window", r.source);
        // rounding only: a reader that lost a contact, a sign or a particle
        // gives differences of order one
        assert!(
            r.max_rel_diff < 1e-12,
            "{}: fields differ from granum's own by {:.3e} (relative) in {}",
            r.source,
            r.max_rel_diff,
            r.worst_field
        );
    }
    // the mapping files are written next to the frames, for `granum cg`
    for f in ["lammps.toml", "mercury.toml", "plain.toml"] {
        assert!(dir.path().join(f).is_file(), "{f}");
    }
    // MercuryDPM writes each free-free contact from both sides
    let fstat = std::fs::read_to_string(dir.path().join("run.fstat")).unwrap();
    let local = std::fs::read_to_string(dir.path().join("dump.contacts")).unwrap();
    let rows = |s: &str| s.lines().filter(|l| !l.starts_with(['#', 'I'])).count();
    let fstat_rows = rows(&fstat);
    // LAMMPS local dump: each contact once (plus the header values per frame)
    assert!(fstat_rows > rows(&local), "{fstat_rows} .fstat rows");
}
