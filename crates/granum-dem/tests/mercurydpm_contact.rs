//! Contact level against MercuryDPM: the scenarios of
//! `tools/mercurydpm/contact_scenarios.txt` (two spheres, a sphere on a
//! fixed and on a moving fixed sphere, a sphere on a flat wall, driven
//! through normal loading, sliding, rolling and twisting past their Coulomb
//! limits and back) run in granum and in MercuryDPM's
//! `LinearViscoelasticFrictionSpecies` (`tools/mercurydpm/contact.cpp`, built
//! by `scripts/build-mercurydpm.sh`), compared step by step: positions,
//! velocities, spins, overlaps, forces and couples.
//!
//! The MercuryDPM side runs when its build is present (`GRANUM_MERCURYDPM`,
//! default `target/mercurydpm`: `bin/granum_contact`); without it the test
//! says so and passes. The series of one MercuryDPM run are also committed
//! (`docs/results/mercurydpm/contact/`, every step), and the second test
//! compares granum against them on every machine.

use granum_dem::*;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Largest difference allowed, relative to the largest magnitude the
/// quantity takes in the series (rounding of the two codes' different
/// orders of the same operations, grown over up to 3000 steps).
const REL_TOL: f64 = 1e-9;

#[derive(Debug, Clone)]
struct Body {
    fixed: bool,
    r: f64,
    x: DVec3,
    v: DVec3,
    w: DVec3,
}

#[derive(Debug, Clone)]
struct Scenario {
    name: String,
    mu: [f64; 3],
    gz: f64,
    dt: f64,
    steps: usize,
    floor: Option<f64>,
    bodies: Vec<Body>,
}

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn nums(words: &[&str], n: usize, file: &Path, line: usize, expect: &str) -> Vec<f64> {
    assert!(
        words.len() == n,
        "{}:{line}: expected {expect}",
        file.display()
    );
    words
        .iter()
        .map(|w| {
            w.parse()
                .unwrap_or_else(|_| panic!("{}:{line}: {w:?} is not a number", file.display()))
        })
        .collect()
}

fn scenarios() -> Vec<Scenario> {
    let file = repo().join("tools/mercurydpm/contact_scenarios.txt");
    let text = std::fs::read_to_string(&file).unwrap();
    let mut out: Vec<Scenario> = Vec::new();
    for (k, raw) in text.lines().enumerate() {
        let line = k + 1;
        let words: Vec<&str> = raw.split('#').next().unwrap().split_whitespace().collect();
        match words.first().copied() {
            None | Some("end") => {}
            Some("scenario") => {
                let v = nums(
                    &words[2..],
                    6,
                    &file,
                    line,
                    "MU_S MU_R MU_T GRAVITY_Z DT STEPS",
                );
                out.push(Scenario {
                    name: words[1].into(),
                    mu: [v[0], v[1], v[2]],
                    gz: v[3],
                    dt: v[4],
                    steps: v[5] as usize,
                    floor: None,
                    bodies: Vec::new(),
                });
            }
            Some("particle") => {
                let v = nums(&words[2..], 10, &file, line, "R X Y Z VX VY VZ WX WY WZ");
                out.last_mut().unwrap().bodies.push(Body {
                    fixed: words[1] == "fixed",
                    r: v[0],
                    x: DVec3::new(v[1], v[2], v[3]),
                    v: DVec3::new(v[4], v[5], v[6]),
                    w: DVec3::new(v[7], v[8], v[9]),
                });
            }
            Some("floor") => {
                out.last_mut().unwrap().floor = Some(nums(&words[1..], 1, &file, line, "Z")[0]);
            }
            Some(w) => panic!("{}:{line}: unknown keyword {w}", file.display()),
        }
    }
    assert!(out.len() >= 4, "the scenario file lost scenarios");
    out
}

/// One step of a series: per particle id (x, v, ω), per contact (p, i)
/// (δ, force on p, couple on p).
#[derive(Debug, Default, Clone)]
struct Step {
    bodies: BTreeMap<i64, [DVec3; 3]>,
    contacts: BTreeMap<(i64, i64), (f64, DVec3, DVec3)>,
}

fn run_granum(sc: &Scenario) -> Vec<Step> {
    let mut p = Particles::new();
    for b in &sc.bodies {
        let kind = if b.fixed { Kind::Fixed } else { Kind::Free };
        let k = p.add_sphere(b.x, b.r, 6.0 / std::f64::consts::PI, 0, kind);
        p.vel[k] = b.v;
        p.omega[k] = b.w;
    }
    let mut cfg = SimConfig::new(sc.dt, Domain::open());
    cfg.gravity = DVec3::new(0.0, 0.0, sc.gz);
    let walls = sc
        .floor
        .map(|z| vec![FlatWall::new(DVec3::new(0.0, 0.0, z), -DVec3::Z, 0)])
        .unwrap_or_default();
    let par = ContactParams::study(2000.0, 2.5, sc.mu[0], sc.mu[1], sc.mu[2]);
    let mut sim = Simulation::new(cfg, p, SpeciesTable::uniform(1, par), walls).unwrap();
    let mut out = Vec::with_capacity(sc.steps);
    for _ in 0..sc.steps {
        sim.step().unwrap();
        let ps = sim.particles();
        let mut s = Step::default();
        for k in 0..ps.len() {
            s.bodies
                .insert(ps.id[k] as i64, [ps.pos[k], ps.vel[k], ps.omega[k]]);
        }
        sim.for_each_contact(|c| {
            let p = ps.id[c.p] as i64;
            let (key, f, t) = match c.partner {
                ContactPartner::Wall(_) => ((p, -1), c.force_on_p, c.couple_on_p),
                ContactPartner::Particle(i) => {
                    let i = ps.id[i] as i64;
                    assert!(p < i, "P is the lower id");
                    ((p, i), c.force_on_p, c.couple_on_p)
                }
            };
            s.contacts.insert(key, (c.delta, f, t));
        });
        out.push(s);
    }
    out
}

fn v3(r: &[f64], k: usize) -> DVec3 {
    DVec3::new(r[k], r[k + 1], r[k + 2])
}

/// Reads `NAME.particles.csv` and `NAME.contacts.csv` (tools/mercurydpm/contact.cpp).
fn read_series(dir: &Path, sc: &Scenario) -> Vec<Step> {
    let mut out = vec![Step::default(); sc.steps];
    let rows = |suffix: &str| -> Vec<Vec<f64>> {
        let path = dir.join(format!("{}.{suffix}.csv", sc.name));
        let text =
            std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        text.lines()
            .skip(1)
            .enumerate()
            .map(|(k, l)| {
                l.split(',')
                    .map(|w| {
                        w.trim().parse().unwrap_or_else(|_| {
                            panic!("{}:{}: {w:?} is not a number", path.display(), k + 2)
                        })
                    })
                    .collect()
            })
            .collect()
    };
    for r in rows("particles") {
        let step = r[0] as usize;
        out[step - 1]
            .bodies
            .insert(r[2] as i64, [v3(&r, 3), v3(&r, 6), v3(&r, 9)]);
    }
    for r in rows("contacts") {
        let step = r[0] as usize;
        out[step - 1]
            .contacts
            .insert((r[1] as i64, r[2] as i64), (r[3], v3(&r, 4), v3(&r, 7)));
    }
    out
}

/// Largest |a − b| of each quantity over the series, against its largest |a|.
#[derive(Debug, Default)]
struct Worst {
    by_quantity: BTreeMap<&'static str, (f64, f64, usize)>,
}

impl Worst {
    fn add(&mut self, q: &'static str, step: usize, a: f64, b: f64) {
        let e = self.by_quantity.entry(q).or_insert((0.0, 0.0, 0));
        let d = (a - b).abs();
        if d > e.0 || d.is_nan() {
            e.0 = d;
            e.2 = step;
        }
        e.1 = e.1.max(a.abs());
    }
    fn add3(&mut self, q: &'static str, step: usize, a: DVec3, b: DVec3) {
        for k in 0..3 {
            self.add(q, step, a[k], b[k]);
        }
    }
}

fn compare(sc: &Scenario, granum: &[Step], mercury: &[Step]) {
    let mut worst = Worst::default();
    let mut contact_steps = 0;
    for (k, (g, m)) in granum.iter().zip(mercury).enumerate() {
        let step = k + 1;
        assert_eq!(
            g.bodies.keys().collect::<Vec<_>>(),
            m.bodies.keys().collect::<Vec<_>>(),
            "{}: particles at step {step}",
            sc.name
        );
        for (id, a) in &g.bodies {
            let b = &m.bodies[id];
            worst.add3("x", step, a[0], b[0]);
            worst.add3("v", step, a[1], b[1]);
            worst.add3("omega", step, a[2], b[2]);
        }
        assert_eq!(
            g.contacts.keys().collect::<Vec<_>>(),
            m.contacts.keys().collect::<Vec<_>>(),
            "{}: contacts at step {step}",
            sc.name
        );
        for (key, a) in &g.contacts {
            let b = &m.contacts[key];
            contact_steps += 1;
            worst.add("delta", step, a.0, b.0);
            worst.add3("force", step, a.1, b.1);
            worst.add3("couple", step, a.2, b.2);
        }
    }
    assert!(contact_steps > 0, "{}: never in contact", sc.name);
    println!(
        "{} ({} steps, {contact_steps} contact-steps):",
        sc.name, sc.steps
    );
    let mut bad = Vec::new();
    for (q, (d, scale, step)) in &worst.by_quantity {
        let rel = if *scale > 0.0 { d / scale } else { *d };
        println!("  {q:7} max |granum - MercuryDPM| = {d:.3e} (scale {scale:.3e}, relative {rel:.2e}, step {step})");
        if rel.is_nan() || rel > REL_TOL {
            bad.push(format!("{q}: {rel:.2e} at step {step}"));
        }
    }
    assert!(
        bad.is_empty(),
        "{}: beyond {REL_TOL:e}: {}",
        sc.name,
        bad.join("; ")
    );
}

/// Steps at which each sub-law (sliding, rolling, torsion) sat at its
/// Coulomb limit, and steps at which it stuck well below it.
fn coulomb_steps(sc: &Scenario, series: &[Step]) -> [(usize, usize); 3] {
    let mut out = [(0, 0); 3];
    let radius: BTreeMap<i64, f64> = sc
        .bodies
        .iter()
        .enumerate()
        .map(|(k, b)| (k as i64, b.r))
        .collect();
    for s in series {
        for (&(p, i), &(_, f, t)) in &s.contacts {
            let (n, d) = if i < 0 {
                (DVec3::Z, 2.0 * radius[&p])
            } else {
                let n = (s.bodies[&p][0] - s.bodies[&i][0]).normalize();
                (n, 2.0 / (1.0 / radius[&p] + 1.0 / radius[&i]))
            };
            let f_n = f.dot(n).abs();
            let torsion = t.dot(n).abs() / d;
            let rolling = (t - t.dot(n) * n).length() / d;
            let sliding = (f - f.dot(n) * n).length();
            for (k, (got, mu)) in [
                (sliding, sc.mu[0]),
                (rolling, sc.mu[1]),
                (torsion, sc.mu[2]),
            ]
            .into_iter()
            .enumerate()
            {
                if mu == 0.0 || f_n == 0.0 {
                    continue;
                }
                let ratio = got / (mu * f_n);
                assert!(
                    ratio <= 1.0 + 1e-9,
                    "{}: sub-law {k} beyond its limit: {ratio}",
                    sc.name
                );
                if ratio >= 1.0 - 1e-9 {
                    out[k].0 += 1;
                } else if ratio < 0.99 {
                    out[k].1 += 1;
                }
            }
        }
    }
    out
}

/// The scenarios drive every sub-law past its Coulomb limit and back
/// (otherwise the comparison would not test the slip branch and its reset).
#[test]
fn the_scenarios_slip_and_stick_in_every_sub_law() {
    let mut total = [(0, 0); 3];
    for sc in scenarios() {
        let c = coulomb_steps(&sc, &run_granum(&sc));
        println!(
            "{}: (slipping, sticking) steps: sliding {:?}, rolling {:?}, torsion {:?}",
            sc.name, c[0], c[1], c[2]
        );
        for k in 0..3 {
            total[k].0 += c[k].0;
            total[k].1 += c[k].1;
        }
    }
    for (k, name) in ["sliding", "rolling", "torsion"].iter().enumerate() {
        assert!(total[k].0 > 10 && total[k].1 > 10, "{name}: {:?}", total[k]);
    }
}

/// The committed MercuryDPM series: granum against them, on every machine.
#[test]
fn granum_matches_the_committed_mercurydpm_series() {
    let dir = repo().join("docs/results/mercurydpm/contact");
    for sc in scenarios() {
        let m = read_series(&dir, &sc);
        compare(&sc, &run_granum(&sc), &m);
    }
}

/// MercuryDPM run now (when its build is present) against granum.
#[test]
fn granum_matches_mercurydpm_run_now() {
    let build = std::env::var_os("GRANUM_MERCURYDPM")
        .map(PathBuf::from)
        .unwrap_or_else(|| repo().join("target/mercurydpm"));
    let bin = build.join("bin/granum_contact");
    if !bin.exists() {
        println!(
            "skipped: no MercuryDPM build at {} (scripts/build-mercurydpm.sh SOURCE_TREE builds it); \
             the committed series are compared by the other test",
            bin.display()
        );
        return;
    }
    let out = tempfile::tempdir().unwrap();
    let status = std::process::Command::new(&bin)
        .arg(repo().join("tools/mercurydpm/contact_scenarios.txt"))
        .arg(out.path())
        .stdout(std::process::Stdio::null())
        .status()
        .unwrap();
    assert!(status.success(), "{} failed: {status}", bin.display());
    for sc in scenarios() {
        compare(&sc, &run_granum(&sc), &read_series(out.path(), &sc));
    }
}
