//! Reader tests on small hand-written files (tests/data) and generated ones.

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use granum_cg::{CgContact, CgParticle, ContactKind};
use granum_ingest::mapping::Unmatched;
use granum_ingest::{open, ColumnSpec, Mapping, Partner, Source};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

fn close(a: [f64; 3], b: [f64; 3]) -> bool {
    (0..3).all(|k| (a[k] - b[k]).abs() < 1e-12)
}

#[track_caller]
fn assert_close(a: [f64; 3], b: [f64; 3]) {
    assert!(close(a, b), "{a:?} != {b:?}");
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn small_mapping() -> Mapping {
    Mapping::from_toml_file(&data("small.toml")).unwrap()
}

/// Owned copy of a frame, for comparisons across readers.
#[derive(Debug, PartialEq)]
struct Owned {
    time: f64,
    particles: Vec<CgParticle>,
    contacts: Vec<CgContact>,
    ids: Vec<u64>,
    contact_ids: Vec<(u64, Partner)>,
}

fn read_all(source: &Source, mapping: &Mapping) -> Vec<Owned> {
    let mut r = open(source, mapping).unwrap();
    let mut out = Vec::new();
    while let Some(f) = r.next_frame().unwrap() {
        out.push(Owned {
            time: f.snapshot.time,
            particles: f.snapshot.particles.to_vec(),
            contacts: f.snapshot.contacts.to_vec(),
            ids: f.ids.to_vec(),
            contact_ids: f.contact_ids.to_vec(),
        });
    }
    out
}

fn err_of(source: &Source, mapping: &Mapping) -> String {
    let mut r = match open(source, mapping) {
        Ok(r) => r,
        Err(e) => return e.to_string(),
    };
    loop {
        match r.next_frame() {
            Ok(Some(_)) => {}
            Ok(None) => panic!("no error"),
            Err(e) => return e.to_string(),
        }
    }
}

#[test]
fn lammps_dump_parses_orients_and_computes_geometry() {
    let src = Source::lammps(data("small.atoms"), Some(data("small.contacts")));
    let mut r = open(&src, &small_mapping()).unwrap();

    let f = r.next_frame().unwrap().unwrap();
    assert_eq!(f.timestep, Some(1000));
    assert_eq!(f.snapshot.time, 1000.0 * 0.001);
    // free particles only (types 1), in id order
    assert_eq!(f.ids, &[1, 2, 3]);
    assert_eq!(f.stats.fixed_particles, 2);
    assert_eq!(f.stats.zero_rows, 1, "the all-zero row 2-3");
    assert_eq!(f.stats.non_free_rows, 1, "the fixed-fixed row 5-4");
    let p1 = f.snapshot.particles[0];
    assert_eq!(p1.pos, [0.4, 5.0, 5.0]);
    assert_eq!(p1.vel, [0.1, 0.0, 0.0]);
    assert_eq!(p1.mass, 1.0);
    assert_eq!(f.omega.unwrap()[0], [0.0, 0.0, 1.0]);
    assert_eq!(
        f.contact_ids,
        &[
            (1, Partner::Particle(2)),
            (1, Partner::Particle(3)),
            (1, Partner::Particle(4)),
        ]
    );
    let c = f.snapshot.contacts;

    // 1-2, written as (2, 1) with the force on 2 = (1, 0.3, 0) (normal fx
    // plus tangential p2): P = 1, so the force flips.
    assert_eq!(c[0].kind, ContactKind::IToP);
    assert_close(c[0].force_on_p, [-1.0, -0.3, 0.0]);
    assert_close(c[0].branch, [-0.9, 0.0, 0.0]); // x_1 - x_2
    assert_close(c[0].normal, [-1.0, 0.0, 0.0]); // from I = 2 to P = 1
                                                 // r = 0.9, delta = 0.1, c = x_P - (R_P - delta/2) n = 0.4 + 0.45
    assert_close(c[0].contact_point, [0.85, 5.0, 5.0]);
    assert_eq!(c[0].x_p, [0.4, 5.0, 5.0]);

    // 1-3 across the periodic x boundary: x_1 - x_3 = 0.4 - 9.5 + 10
    assert_eq!(c[1].kind, ContactKind::IToP);
    assert_close(c[1].branch, [0.9, 0.0, 0.0]);
    assert_close(c[1].normal, [1.0, 0.0, 0.0]);
    assert_close(c[1].contact_point, [-0.05, 5.0, 5.0]);
    assert_close(c[1].force_on_p, [0.5, 0.0, 0.1]);

    // 1-4, 4 is fixed and written first with the force on 4: the free 1 is
    // P, the force flips, CONTACT_TO_P with branch x_P - c.
    assert_eq!(c[2].kind, ContactKind::ContactToP);
    assert_close(c[2].force_on_p, [-0.2, 0.0, 2.0]);
    assert_close(c[2].normal, [0.0, 0.0, 1.0]);
    assert_close(c[2].contact_point, [0.4, 5.0, 4.55]);
    assert_close(c[2].branch, [0.0, 0.0, 0.45]);
    assert_close(c[2].segment_start(), c[2].contact_point);

    // torques summed from the contacts: P gets (c - x_P) x F, I gets
    // (c - x_I) x (-F). Particle 1: (0.45, 0, 0) x (-1, -0.3, 0)
    // + (-0.45, 0, 0) x (0.5, 0, 0.1) + (0, 0, -0.45) x (-0.2, 0, 2)
    assert_close(f.snapshot.particles[0].torque, [0.0, 0.135, -0.135]);
    // particle 2 is I of the first contact: c - x_2 = (0.85 - 1.3, 0, 0)
    let t2 = cross([-0.45, 0.0, 0.0], [1.0, 0.3, 0.0]);
    assert_close(f.snapshot.particles[1].torque, t2);

    // second frame: tilted box, the contact crosses the periodic y boundary
    let f = r.next_frame().unwrap().unwrap();
    assert_eq!(f.timestep, Some(2000));
    assert_eq!(f.sim_box.tilt, [2.0, 0.0, 0.0]);
    assert_eq!(
        f.sim_box.hi,
        [10.0, 10.0, 10.0],
        "bounds minus the tilt extent"
    );
    let c = f.snapshot.contacts[0];
    // x_1 - x_2 = (5 - 6.9, 0.2 - 9.5, 0) + b, b = (xy, ly, 0) = (2, 10, 0)
    let d = [5.0 - 6.9 + 2.0, 0.2 - 9.5 + 10.0, 0.0];
    assert_close(c.branch, d);
    let r12 = (d[0] * d[0] + d[1] * d[1]).sqrt();
    let n = [d[0] / r12, d[1] / r12, 0.0];
    assert_close(c.normal, n);
    let delta = 0.8 - r12;
    let cp = [
        5.0 - (0.4 - delta / 2.0) * n[0],
        0.2 - (0.4 - delta / 2.0) * n[1],
        5.0,
    ];
    assert_close(c.contact_point, cp);
    assert!(r.next_frame().unwrap().is_none());
}

#[test]
fn plain_csv_and_lammps_dump_give_identical_snapshots() {
    let lammps = read_all(
        &Source::lammps(data("small.atoms"), Some(data("small.contacts"))),
        &small_mapping(),
    );
    // the same mapping minus the LAMMPS column names (the CSV uses the
    // plain defaults id1, id2, fx, ...)
    let mut m = small_mapping();
    m.contacts = Default::default();
    let plain = read_all(&Source::PlainDir(data("plain")), &m);
    assert_eq!(plain.len(), 1);
    assert_eq!(plain[0], lammps[0]);
}

#[test]
fn mercury_data_and_fstat() {
    let m = Mapping::from_toml_file(&data("small_mercury.toml")).unwrap();
    let src = Source::mercury(data("small.data"), Some(data("small.fstat")));
    let mut r = open(&src, &m).unwrap();
    let f = r.next_frame().unwrap().unwrap();
    assert_eq!(f.snapshot.time, 0.5);
    // index 0 is fixed (species 1), index 4 is a ghost line after the N = 4
    assert_eq!(f.ids, &[1, 2, 3]);
    assert_eq!(f.stats.fixed_particles, 1);
    assert_eq!(f.stats.ghost_particles, 1);
    assert_eq!(f.stats.non_free_rows, 1, "the mirrored line 2 -> 1");
    // mass from the density: 4/3 pi (6/pi) r^3 = 8 r^3
    assert!((f.snapshot.particles[0].mass - 1.0).abs() < 1e-12);
    assert_eq!(f.snapshot.particles[0].vel, [0.1, 0.0, 0.0]);
    assert_eq!(f.omega.unwrap()[0], [0.0, 0.0, 0.2]);
    assert_eq!(
        f.contact_ids,
        &[
            (1, Partner::Particle(0)),
            (1, Partner::Particle(2)),
            (2, Partner::Wall(0)),
            (3, Partner::Particle(4)),
        ]
    );
    let c = f.snapshot.contacts;
    // fixed particle 0 below 1: force f_n n with n towards the first index
    assert_eq!(c[0].kind, ContactKind::ContactToP);
    assert_close(c[0].force_on_p, [0.0, 0.0, 4.0]);
    assert_close(c[0].contact_point, [5.0, 5.0, 0.85]);
    assert_close(c[0].branch, [0.0, 0.0, 0.45]);
    // 1-2 from the line of 1: f_n n + f_t t
    assert_eq!(c[1].kind, ContactKind::IToP);
    assert_close(c[1].force_on_p, [-3.0, 0.0, 0.5]);
    assert_close(c[1].branch, [-0.9, 0.0, 0.0]);
    assert_close(c[1].contact_point, [5.45, 5.0, 1.3]);
    // the wall line has normal and tangent flipped into the wall: the force
    // on 2 points away from the wall
    assert_eq!(c[2].kind, ContactKind::ContactToP);
    assert_close(c[2].force_on_p, [-2.0, 0.0, 0.0]);
    assert_close(c[2].normal, [-1.0, 0.0, 0.0]);
    assert_close(c[2].branch, [5.9 - 6.35, 0.0, 0.0]);
    // the ghost partner is already the periodic image
    assert_eq!(c[3].kind, ContactKind::IToP);
    assert_close(c[3].branch, [0.0, 0.9, 0.0]);
    assert_close(c[3].force_on_p, [0.0, 1.0, 0.0]);

    let f = r.next_frame().unwrap().unwrap();
    assert_eq!(f.snapshot.time, 1.0);
    assert_eq!(f.snapshot.contacts.len(), 0);
    assert_eq!(f.ids, &[1, 2, 3]);
    assert!(r.next_frame().unwrap().is_none());
}

/// Writes a LAMMPS atom dump and local dump of `frames` frames: a chain of
/// `n` touching particles along x in a periodic box, one contact per
/// neighbour pair, ids shuffled per frame.
fn write_chain(dir: &Path, frames: usize, n: usize) -> (PathBuf, PathBuf) {
    use std::fmt::Write;
    let mut a = String::new();
    let mut c = String::new();
    let lx = n as f64 * 0.9;
    for f in 0..frames {
        let ts = 100 * f;
        writeln!(a, "ITEM: TIMESTEP\n{ts}\nITEM: NUMBER OF ATOMS\n{n}").unwrap();
        writeln!(a, "ITEM: BOX BOUNDS pp pp pp\n0 {lx}\n0 10\n0 10").unwrap();
        writeln!(a, "ITEM: ATOMS id type x y z vx vy vz radius mass").unwrap();
        for k in 0..n {
            let k = (k * 7 + f) % n; // a different row order every frame
            let x = 0.9 * k as f64 + 0.001 * f as f64;
            writeln!(a, "{} 1 {x} 5 5 0.1 0 0 0.5 1", k + 1).unwrap();
        }
        writeln!(c, "ITEM: TIMESTEP\n{ts}\nITEM: NUMBER OF ENTRIES\n{n}").unwrap();
        writeln!(c, "ITEM: BOX BOUNDS pp pp pp\n0 {lx}\n0 10\n0 10").unwrap();
        writeln!(c, "ITEM: ENTRIES c_ids[1] c_ids[2] c_pl[1] c_pl[2] c_pl[3]").unwrap();
        for k in 0..n {
            let j = (k + 1) % n;
            writeln!(c, "{} {} -1 0 0", k + 1, j + 1).unwrap();
        }
    }
    let pa = dir.join("chain.atoms");
    let pc = dir.join("chain.contacts");
    std::fs::write(&pa, a).unwrap();
    std::fs::write(&pc, c).unwrap();
    (pa, pc)
}

fn chain_mapping() -> Mapping {
    let mut m = Mapping::default();
    m.time.dt = Some(0.01);
    m.contacts.id1 = Some("c_ids[1]".into());
    m.contacts.id2 = Some("c_ids[2]".into());
    m.contacts.fx = Some("c_pl[1]".into());
    m.contacts.fy = Some("c_pl[2]".into());
    m.contacts.fz = Some("c_pl[3]".into());
    m
}

#[test]
fn streaming_reuses_buffers_and_reports_progress() {
    let dir = tempfile::tempdir().unwrap();
    let (pa, pc) = write_chain(dir.path(), 400, 40);
    let src = Source::lammps(&pa, Some(&pc));
    let mut r = open(&src, &chain_mapping()).unwrap();
    let seen: Arc<Mutex<Vec<granum_ingest::Progress>>> = Arc::default();
    let s2 = seen.clone();
    r.set_progress(Box::new(move |p| s2.lock().unwrap().push(*p)));
    let mut after_warmup = None;
    let mut frames = 0;
    while let Some(f) = r.next_frame().unwrap() {
        assert_eq!(f.snapshot.particles.len(), 40);
        assert_eq!(f.snapshot.contacts.len(), 40);
        assert_eq!(f.timestep, Some(100 * frames as u64));
        assert_eq!(f.index, frames);
        // every contact across the periodic boundary too has |branch| = 0.9
        for c in f.snapshot.contacts {
            let l = (c.branch[0].powi(2) + c.branch[1].powi(2) + c.branch[2].powi(2)).sqrt();
            assert!((l - 0.9).abs() < 1e-9, "{l}");
        }
        frames += 1;
        if frames == 3 {
            after_warmup = Some(r.buffers());
        }
    }
    assert_eq!(frames, 400);
    // one frame in memory: the buffers do not grow with the frame count
    assert_eq!(r.buffers(), after_warmup.unwrap());
    assert!(r.buffers().bytes < 64 * 1024 * 40, "{:?}", r.buffers());
    let seen = seen.lock().unwrap();
    assert_eq!(seen.len(), 401, "one report per frame and one at the end");
    assert!(seen.windows(2).all(|w| w[0].bytes_read <= w[1].bytes_read));
    let last = seen.last().unwrap();
    assert_eq!(last.bytes_read, last.bytes_total);
    assert_eq!(last.frames, 400);
    assert_eq!(last.fraction(), 1.0);
}

#[test]
fn multi_file_and_gzip_sources_read_as_one_stream() {
    let dir = tempfile::tempdir().unwrap();
    let (pa, pc) = write_chain(dir.path(), 6, 5);
    // split the atom dump into one file per frame, gzip the second half
    let text = std::fs::read_to_string(&pa).unwrap();
    let mut parts: Vec<String> = text
        .split("ITEM: TIMESTEP\n")
        .filter(|s| !s.is_empty())
        .map(|s| format!("ITEM: TIMESTEP\n{s}"))
        .collect();
    assert_eq!(parts.len(), 6);
    let mut files = Vec::new();
    for (k, p) in parts.drain(..).enumerate() {
        let path = if k < 3 {
            let path = dir.path().join(format!("dump.{k}"));
            std::fs::write(&path, p).unwrap();
            path
        } else {
            let path = dir.path().join(format!("dump.{k}.gz"));
            let mut enc = flate2_encoder();
            std::io::Write::write_all(&mut enc, p.as_bytes()).unwrap();
            std::fs::write(&path, enc.finish().unwrap()).unwrap();
            path
        };
        files.push(path);
    }
    let src = Source::Lammps {
        atoms: files,
        contacts: Some(vec![pc.clone()]),
    };
    let split = read_all(&src, &chain_mapping());
    let whole = read_all(&Source::lammps(&pa, Some(&pc)), &chain_mapping());
    assert_eq!(split.len(), 6);
    assert_eq!(split, whole);
}

fn flate2_encoder() -> flate2::write::GzEncoder<Vec<u8>> {
    flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast())
}

#[test]
fn frames_are_matched_by_timestep() {
    let dir = tempfile::tempdir().unwrap();
    let (pa, pc) = write_chain(dir.path(), 4, 5);
    // drop the contact frame at timestep 100 and add one at 9999
    let text = std::fs::read_to_string(&pc).unwrap();
    let frames: Vec<&str> = text
        .split("ITEM: TIMESTEP\n")
        .filter(|s| !s.is_empty())
        .collect();
    let mut out = String::new();
    for (k, f) in frames.iter().enumerate() {
        if k != 1 {
            out.push_str("ITEM: TIMESTEP\n");
            out.push_str(f);
        }
    }
    out.push_str(&format!(
        "ITEM: TIMESTEP\n9999\n{}",
        frames[0].split_once('\n').unwrap().1
    ));
    std::fs::write(&pc, out).unwrap();
    let src = Source::lammps(&pa, Some(&pc));

    let e = err_of(&src, &chain_mapping());
    assert_eq!(
        e,
        format!(
            "{}, frame at timestep 100, line 15: this atom frame has no contact frame in {} (the \
             next there is at timestep 200); expected the same timesteps in both dumps (or \
             frames.unmatched = \"skip\")",
            pa.display(),
            pc.display()
        )
    );
    let mut m = chain_mapping();
    m.frames.unmatched = Unmatched::Skip;
    let got = read_all(&src, &m);
    let times: Vec<f64> = got.iter().map(|f| f.time).collect();
    assert_eq!(times, [0.0, 2.0, 3.0]);
}

#[test]
fn particle_dump_alone_gives_snapshots_without_contacts() {
    let src = Source::Lammps {
        atoms: vec![data("small.atoms")],
        contacts: None,
    };
    let got = read_all(&src, &small_mapping());
    assert_eq!(got.len(), 2);
    assert!(got.iter().all(|f| f.contacts.is_empty()));
    assert!(got[0].particles.iter().all(|p| p.torque == [0.0; 3]));
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

const ATOMS_2000: &str = "ITEM: TIMESTEP
2000
ITEM: NUMBER OF ATOMS
2
ITEM: BOX BOUNDS ff ff ff
0 10
0 10
0 10
ITEM: ATOMS id type x y z vx vy vz radius mass
1 1 1.0 5 5 0 0 0 0.5 1
2 1 1.9 5 5 0 0 0 0.5 1
";

#[test]
fn error_names_file_frame_line_and_column() {
    let dir = tempfile::tempdir().unwrap();
    let atoms = write(dir.path(), "dump.atoms", ATOMS_2000);
    // the header names only three c_pl columns: p1 (c_pl[4]) is missing
    let contacts = write(
        dir.path(),
        "dump.contacts",
        "ITEM: TIMESTEP\n1000\nITEM: NUMBER OF ENTRIES\n0\nITEM: BOX BOUNDS ff ff ff\n0 10\n0 \
         10\n0 10\nITEM: ENTRIES c_ids[1] c_ids[2] c_pl[1] c_pl[2] c_pl[3] c_pl[4] c_pl[5] \
         c_pl[6]\nITEM: TIMESTEP\n2000\nITEM: NUMBER OF ENTRIES\n1\nITEM: BOX BOUNDS ff ff ff\n0 \
         10\n0 10\n0 10\nITEM: ENTRIES c_ids[1] c_ids[2] c_pl[1] c_pl[2] c_pl[3]\n1 2 1 0 0\n",
    );
    let mut m = small_mapping();
    m.frames.unmatched = Unmatched::Skip;
    let e = err_of(&Source::lammps(&atoms, Some(&contacts)), &m);
    assert_eq!(
        e,
        format!(
            "{}, frame at timestep 2000, line 18: column 'c_pl[4]' missing; expected the x force \
             on the first atom (mapping key contacts.fx); the header has: c_ids[1] c_ids[2] \
             c_pl[1] c_pl[2] c_pl[3]",
            contacts.display()
        )
    );

    // a value that is not a number
    let bad = write(
        dir.path(),
        "bad.atoms",
        &ATOMS_2000.replace("1.9 5 5 0 0 0", "1.9 5 5 abc 0 0"),
    );
    let e = err_of(
        &Source::Lammps {
            atoms: vec![bad.clone()],
            contacts: None,
        },
        &small_mapping(),
    );
    assert_eq!(
        e,
        format!(
            "{}, frame at timestep 2000, line 11: column 'vx' value 'abc' is not a number; \
             expected the x velocity (mapping key particles.vx)",
            bad.display()
        )
    );

    // a contact with an atom that is not in the frame
    let c2 = write(
        dir.path(),
        "c2",
        "ITEM: TIMESTEP\n2000\nITEM: NUMBER OF ENTRIES\n2\nITEM: BOX BOUNDS ff ff ff\n0 10\n0 \
         10\n0 10\nITEM: ENTRIES id1 id2 fx fy fz\n1 2 1 0 0\n2 99 1 0 0\n",
    );
    let mut plain_names = small_mapping();
    plain_names.contacts = Default::default();
    let e = err_of(&Source::lammps(&atoms, Some(&c2)), &plain_names);
    assert_eq!(
        e,
        format!(
            "{}, frame at timestep 2000, line 11: column 'id2' id 99 is not a particle of this \
             frame; expected the id of a particle listed in {} at the same frame",
            c2.display(),
            atoms.display()
        )
    );

    // too few rows
    let short = write(
        dir.path(),
        "short.atoms",
        &ATOMS_2000.replace("2\nITEM: BOX", "3\nITEM: BOX"),
    );
    let e = err_of(
        &Source::Lammps {
            atoms: vec![short.clone()],
            contacts: None,
        },
        &small_mapping(),
    );
    assert_eq!(
        e,
        format!(
            "{}, frame at timestep 2000, line 11: the file ends with 1 rows of the frame missing; \
             expected as many rows as the frame's count",
            short.display()
        )
    );

    // a row with a value too many
    let wide = write(
        dir.path(),
        "wide.atoms",
        &ATOMS_2000.replace("0.5 1\n2", "0.5 1 7\n2"),
    );
    let e = err_of(
        &Source::Lammps {
            atoms: vec![wide.clone()],
            contacts: None,
        },
        &small_mapping(),
    );
    assert!(
        e.starts_with(&format!(
            "{}, frame at timestep 2000, line 10: the row has 11 values",
            wide.display()
        )),
        "{e}"
    );

    // no time per timestep
    let e = err_of(
        &Source::Lammps {
            atoms: vec![atoms.clone()],
            contacts: None,
        },
        &Mapping::default(),
    );
    assert_eq!(
        e,
        format!(
            "{}, frame at timestep 2000, line 1: the dump gives no time (no ITEM: TIME); expected \
             the time per timestep (mapping key time.dt)",
            atoms.display()
        )
    );

    // swapped files
    let e = err_of(&Source::lammps(&contacts, Some(&atoms)), &small_mapping());
    assert!(
        e.contains("'ITEM: NUMBER OF ENTRIES' means this is a local dump"),
        "{e}"
    );
    assert!(
        e.contains("are the particle and contact files swapped?"),
        "{e}"
    );

    // the same contact twice
    let dup = write(
        dir.path(),
        "dup",
        "ITEM: TIMESTEP\n2000\nITEM: NUMBER OF ENTRIES\n2\nITEM: BOX BOUNDS ff ff ff\n0 10\n0 \
         10\n0 10\nITEM: ENTRIES id1 id2 fx fy fz\n1 2 1 0 0\n2 1 -1 0 0\n",
    );
    let e = err_of(&Source::lammps(&atoms, Some(&dup)), &plain_names);
    assert_eq!(
        e,
        format!(
            "{}, frame at timestep 2000, line 11: the contact of particle 1 with particle 2 is \
             given twice (lines 10 and 11); expected each contact once per frame",
            dup.display()
        )
    );
}

#[test]
fn plain_and_mercury_errors_have_locations_too() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(
        dir.path(),
        "particles.csv",
        "# time = 2.5\nid,x,y,z,vx,vy,vz,radius\n1,0,0,0,0,0,0,0.5\n",
    );
    let e = err_of(&Source::plain(&p, None::<&Path>), &Mapping::default());
    assert_eq!(
        e,
        format!(
            "{}, frame 0, line 3: no mass for the particle; expected a mass column (mapping key \
             particles.mass) or a particle density (mapping key particles.density)",
            p.display()
        )
    );
    let p = write(dir.path(), "p2.csv", "id,x,y,z,vx,vy,vz\n1,0,0,0,0,0\n");
    let mut m = Mapping::default();
    m.time.dt = Some(1.0);
    let e = err_of(
        &Source::Plain {
            frames: vec![granum_ingest::PlainFrame {
                particles: p.clone(),
                contacts: None,
                timestep: Some(7),
            }],
        },
        &m,
    );
    assert_eq!(
        e,
        format!(
            "{}, frame at timestep 7, line 2: the row has 6 fields but the header names 7 \
             columns; expected 7 comma-separated values",
            p.display()
        )
    );

    // an .fstat index beyond the .data frame
    let d = write(
        dir.path(),
        "m.data",
        "1 0.5 0 0 0 1 1 1\n0.5 0.5 0.5 0 0 0 0.5 0 0 0 0 0 0 0\n",
    );
    let f = write(
        dir.path(),
        "m.fstat",
        "# 0.5 1\n# 0 0 0 1 1 1\n# 0.5 0.5 0 0 0 0\n0.5 0 3 0 0 0 0.1 0 1 0 1 0 0 0 0 0\n",
    );
    let mut m = Mapping::default();
    m.particles.density = Some(1.0);
    let e = err_of(&Source::mercury(&d, Some(&f)), &m);
    assert_eq!(
        e,
        format!(
            "{}, frame at time 0.5, line 4: column 'j (column 3)' particle index 3 is not in the \
             .data frame (1 particles); expected an index below 1 (periodic ghosts must be in the \
             .data file)",
            f.display()
        )
    );
    // times that do not match
    let f2 = write(
        dir.path(),
        "m2.fstat",
        "# 0.7 1\n# 0 0 0 1 1 1\n# 0.5 0.5 0 0 0 0\n",
    );
    let e = err_of(&Source::mercury(&d, Some(&f2)), &m);
    assert!(
        e.starts_with(&format!(
            "{}, frame at time 0.5, line 1: this .data frame has no .fstat frame",
            d.display()
        )),
        "{e}"
    );
}

#[test]
fn liggghts_torque_and_lammps_rolling_give_the_couple() {
    let dir = tempfile::tempdir().unwrap();
    let atoms = write(dir.path(), "a", ATOMS_2000);
    // LIGGGHTS compute pair/gran/local id force torque: 9 columns
    // particle 1 at x = 1, 2 at x = 1.9; c = (1.45, 5, 5); force on 1 with a
    // tangential part; torque on 1 = (c - x_1) x F + couple
    let f1 = [-2.0, 0.5, 0.0];
    let couple = [0.01, 0.02, 0.03];
    let lever = [0.45, 0.0, 0.0];
    let lxf = cross(lever, f1);
    let tq = [lxf[0] + couple[0], lxf[1] + couple[1], lxf[2] + couple[2]];
    let c =
        write(
            dir.path(),
            "c",
            &format!(
            "ITEM: TIMESTEP\n2000\nITEM: NUMBER OF ENTRIES\n1\nITEM: BOX BOUNDS ff ff ff\n0 10\n0 \
             10\n0 10\nITEM: ENTRIES {}\n1 2 0 {} {} {} {:.17} {:.17} {:.17}\n",
            (1..=9).map(|k| format!("c_cpgl[{k}]")).collect::<Vec<_>>().join(" "),
            f1[0],
            f1[1],
            f1[2],
            tq[0],
            tq[1],
            tq[2]
        ),
        );
    let m = Mapping::from_toml_str(
        "[time]\ndt = 1.0\n[contacts.liggghts]\ncompute = \"cpgl\"\nkeywords = [\"id\", \"force\", \"torque\"]\n",
        Path::new("m.toml"),
    )
    .unwrap();
    let got = read_all(&Source::lammps(&atoms, Some(&c)), &m);
    let ct = got[0].contacts[0];
    assert_close(ct.couple_on_p, couple);
    assert_close(ct.force_on_p, f1);
    // the particle torque is the file's torque again
    assert_close(got[0].particles[0].torque, tq);

    // LAMMPS pair granular: couple on I = R_eff n x f_r + tau_twist n,
    // n = (x_I - x_J)/r = (-1, 0, 0) for I = 2 ... here the first atom is 2
    let c = write(
        dir.path(),
        "c3",
        "ITEM: TIMESTEP\n2000\nITEM: NUMBER OF ENTRIES\n1\nITEM: BOX BOUNDS ff ff ff\n0 10\n0 \
         10\n0 10\nITEM: ENTRIES c_ids[1] c_ids[2] c_pl[1] c_pl[2] c_pl[3] c_pl[4] c_pl[5] \
         c_pl[6] c_pl[7] c_pl[8] c_pl[9] c_pl[10]\n2 1 1 0 0 0 0 0 0 0.5 0 0.3\n",
    );
    let m = Mapping::from_toml_str(
        "[time]\ndt = 1.0\n[contacts.lammps]\nids = \"ids\"\npair = \"pl\"\nvalues = [\"fx\", \"fy\", \"fz\", \"p1\", \"p2\", \"p3\", \"p5\", \"p6\", \"p7\", \"p9\"]\n",
        Path::new("m.toml"),
    )
    .unwrap();
    let got = read_all(&Source::lammps(&atoms, Some(&c)), &m);
    let ct = got[0].contacts[0];
    // first atom 2, n_21 = (1, 0, 0); R_eff = 0.25; f_r = (0, 0.5, 0)
    let on_2 = [0.3, 0.0, 0.25 * 0.5];
    assert_close(ct.couple_on_p, [-on_2[0], -on_2[1], -on_2[2]]);
    assert_close(ct.force_on_p, [-1.0, 0.0, 0.0]);
}

#[test]
fn scaled_positions_and_diameters() {
    let dir = tempfile::tempdir().unwrap();
    let a = write(
        dir.path(),
        "a",
        "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS xy xz yz pp pp pp\n-1 12 \
         2\n0 10 0\n0 10 0\nITEM: ATOMS id type xs ys zs vx vy vz diameter\n1 1 0.5 0.5 0.5 0 0 0 \
         1.0\n",
    );
    let mut m = Mapping::default();
    m.time.dt = Some(1.0);
    m.particles.density = Some(6.0 / std::f64::consts::PI);
    let mut r = open(
        &Source::Lammps {
            atoms: vec![a],
            contacts: None,
        },
        &m,
    )
    .unwrap();
    let f = r.next_frame().unwrap().unwrap();
    // lo = (-1, 0, 0), lx = 11: x = -1 + 5.5 + 0.5 * 2
    assert_close(f.snapshot.particles[0].pos, [5.5, 5.0, 5.0]);
    assert_eq!(f.radii, &[0.5]);
    assert!((f.snapshot.particles[0].mass - 1.0).abs() < 1e-12);
}

#[test]
fn summed_columns_and_positional_names() {
    let dir = tempfile::tempdir().unwrap();
    let atoms = write(dir.path(), "a", ATOMS_2000);
    let c = write(
        dir.path(),
        "c",
        "ITEM: TIMESTEP\n2000\nITEM: NUMBER OF ENTRIES\n1\nITEM: BOX BOUNDS ff ff ff\n0 10\n0 \
         10\n0 10\nITEM: ENTRIES a b c d e f g\n1 2 -1 0 0 -0.5 0.25\n",
    );
    let mut m = Mapping::default();
    m.time.dt = Some(1.0);
    m.contacts.id1 = Some("#1".into());
    m.contacts.id2 = Some("b".into());
    m.contacts.fx = Some(ColumnSpec::Sum(vec!["c".into(), "f".into()]));
    m.contacts.fy = Some("#7".into());
    m.contacts.fz = Some("#4".into());
    let got = read_all(&Source::lammps(&atoms, Some(&c)), &m);
    assert_close(got[0].contacts[0].force_on_p, [-1.5, 0.25, 0.0]);
}

#[test]
fn frames_feed_the_coarse_grainer() {
    use granum_cg::{CoarseGrainer, Gaussian, Grid, TimeAverager};
    let dir = tempfile::tempdir().unwrap();
    // a compressed chain along x at z = 5: the contact pressure is positive
    let (pa, pc) = write_chain(dir.path(), 5, 40);
    let cg = CoarseGrainer::new(Gaussian::new(1.0).unwrap(), Grid::study_default());
    let mut avg = TimeAverager::new(&cg, 0.0, 10.0, 1).unwrap();
    let n = granum_ingest::for_each_frame(
        &Source::lammps(&pa, Some(&pc)),
        &chain_mapping(),
        |f| {
            avg.add_snapshot(&cg, &f.snapshot).unwrap();
            Ok(())
        },
        |_| {},
    )
    .unwrap();
    assert_eq!(n, 5);
    let fields = avg.fields().unwrap();
    assert_eq!(fields.meta.n_samples, 5);
    let p = fields.get("contact_pressure").unwrap();
    let max = p.values.iter().cloned().fold(f64::MIN, f64::max);
    let min = p.values.iter().cloned().fold(f64::MAX, f64::min);
    assert!(max > 0.0 && min > -1e-12, "{min} {max}");
}

#[test]
fn lammps_time_item_and_rounded_ids() {
    let dir = tempfile::tempdir().unwrap();
    let atoms = write(
        dir.path(),
        "a",
        &format!("ITEM: UNITS\nlj\nITEM: TIME\n0.125\n{ATOMS_2000}"),
    );
    let got = read_all(
        &Source::Lammps {
            atoms: vec![atoms.clone()],
            contacts: None,
        },
        &Mapping::default().with_density(),
    );
    assert_eq!(got[0].time, 0.125, "ITEM: TIME wins over timestep x dt");
    let c = write(
        dir.path(),
        "c",
        "ITEM: TIMESTEP\n2000\nITEM: NUMBER OF ENTRIES\n1\nITEM: BOX BOUNDS ff ff ff\n0 10\n0 \
         10\n0 10\nITEM: ENTRIES id1 id2 fx fy fz\n1 1.23457e+06 1 0 0\n",
    );
    let e = err_of(
        &Source::lammps(&atoms, Some(&c)),
        &Mapping::default().with_density(),
    );
    assert!(
        e.starts_with(&format!(
            "{}, frame at timestep 2000, line 10: column 'id2' value '1.23457e+06' may have lost \
             digits",
            c.display()
        )),
        "{e}"
    );
}

trait WithDensity {
    fn with_density(self) -> Self;
}

impl WithDensity for Mapping {
    fn with_density(mut self) -> Self {
        self.particles.density = Some(1.0);
        self
    }
}

#[test]
fn mercury_unmatched_frames_can_be_skipped() {
    let dir = tempfile::tempdir().unwrap();
    let d = write(
        dir.path(),
        "m.data",
        "1 0.5 0 0 0 1 1 1\n0.5 0.5 0.5 0 0 0 0.5 0 0 0 0 0 0 0\n\
         1 1.0 0 0 0 1 1 1\n0.5 0.5 0.5 0 0 0 0.5 0 0 0 0 0 0 0\n",
    );
    let f = write(
        dir.path(),
        "m.fstat",
        "# 0.25 1\n# 0 0 0 1 1 1\n# 0.5 0.5 0 0 0 0\n# 1.0 1\n# 0 0 0 1 1 1\n# 0.5 0.5 0 0 0 0\n",
    );
    let mut m = Mapping::default().with_density();
    let e = err_of(&Source::mercury(&d, Some(&f)), &m);
    assert!(
        e.starts_with(&format!(
            "{}, frame at time 0.25, line 1: this .fstat frame has no .data frame",
            f.display()
        )),
        "{e}"
    );
    m.frames.unmatched = Unmatched::Skip;
    let got = read_all(&Source::mercury(&d, Some(&f)), &m);
    let times: Vec<f64> = got.iter().map(|f| f.time).collect();
    assert_eq!(times, [1.0], "0.5 has no .fstat frame, 0.25 no .data frame");
}

#[test]
fn mercury_two_dimensional_data() {
    let dir = tempfile::tempdir().unwrap();
    let d = write(
        dir.path(),
        "m2.data",
        "2 0.5 0 0 10 10\n1 1 0.1 0.2 0.5 0 0 0\n1.9 1 0 0 0.5 0 0 0\n",
    );
    let got = read_all(
        &Source::mercury(&d, None::<&Path>),
        &Mapping::default().with_density(),
    );
    assert_eq!(got[0].ids, [0, 1]);
    assert_eq!(got[0].particles[0].pos, [1.0, 1.0, 0.0]);
    assert_eq!(got[0].particles[0].vel, [0.1, 0.2, 0.0]);
    assert!(got[0].contacts.is_empty());
}
