//! A simulation's state written as other DEM codes write theirs: a LAMMPS
//! custom atom dump with a local dump of the contacts, MercuryDPM `.data` +
//! `.fstat`, and the plain CSV pair per frame (docs/formats.md), each with
//! the mapping file that `granum cg` needs to read it back.
//!
//! What for: the readers of `granum-ingest` are checked against the engine's
//! own contacts on a realistic state (every source must give granum's own
//! coarse-grained fields), and their reading rate is measured on the same
//! frames (`granum bench ingest`). Free particles of the state are type 1
//! (MercuryDPM species 0), fixed ones type 2 (species 1); ids are the
//! engine's ids + 1. Numbers are written in the shortest form that reads
//! back to the same bits.
//!
//! Per format, what the file cannot hold: the LAMMPS local dump has no wall
//! contacts (LAMMPS lists none for `fix wall/gran`), so a state with wall
//! contacts is refused; `.fstat` has no couples (rolling and torsion couples
//! read back as zero) and `.data` no masses (the mapping gives the one
//! particle density, so the state must have one).

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use granum_dem::{ContactPartner, ContactView, DVec3, Kind, Simulation};
use granum_ingest::{Mapping, Source};

/// Why a state could not be exported.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// A file could not be written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Cause.
        source: std::io::Error,
    },
    /// The state has something a format cannot hold.
    #[error("{0}")]
    Unsupported(String),
    /// A written mapping did not read back (a bug).
    #[error(transparent)]
    Mapping(#[from] granum_ingest::IngestError),
}

/// The box written into the files: bounds and periodic axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExportBox {
    /// Lower corner.
    pub lo: [f64; 3],
    /// Upper corner.
    pub hi: [f64; 3],
    /// Periodic axes.
    pub periodic: [bool; 3],
}

/// One written source: how to read it back.
#[derive(Debug, Clone)]
pub struct Exported {
    /// `lammps`, `mercury` or `plain`.
    pub format: &'static str,
    /// The files.
    pub source: Source,
    /// The mapping they need (also written next to them as `<format>.toml`).
    pub mapping: Mapping,
}

/// Writes frames of a simulation in the three formats, into one directory.
#[derive(Debug)]
pub struct Exporter {
    dir: PathBuf,
    bx: ExportBox,
    dt: f64,
    density: f64,
    atoms: Out,
    local: Out,
    data: Out,
    fstat: Out,
    frames: usize,
}

/// A buffered output file that remembers its path for errors.
#[derive(Debug)]
struct Out {
    path: PathBuf,
    w: BufWriter<File>,
}

impl Out {
    fn create(path: PathBuf) -> Result<Out, ExportError> {
        let f = File::create(&path).map_err(|source| ExportError::Io {
            path: path.clone(),
            source,
        })?;
        Ok(Out {
            path,
            w: BufWriter::new(f),
        })
    }
    fn write(&mut self, s: &str) -> Result<(), ExportError> {
        self.w
            .write_all(s.as_bytes())
            .map_err(|source| ExportError::Io {
                path: self.path.clone(),
                source,
            })
    }
    fn finish(mut self) -> Result<(), ExportError> {
        self.w.flush().map_err(|source| ExportError::Io {
            path: self.path.clone(),
            source,
        })
    }
}

fn write_file(path: &Path, text: &str) -> Result<(), ExportError> {
    std::fs::write(path, text).map_err(|source| ExportError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// `a b c` with the shortest round-trip form of each number.
fn v3(v: DVec3) -> String {
    format!("{} {} {}", v.x, v.y, v.z)
}

fn csv3(v: DVec3) -> String {
    format!("{},{},{}", v.x, v.y, v.z)
}

/// The one density of the particles, m / (4/3 π R³), if they share one
/// (relative spread below 1e-12).
fn common_density(sim: &Simulation) -> Option<f64> {
    let p = sim.particles();
    let rho = |k: usize| p.mass[k] / (4.0 / 3.0 * std::f64::consts::PI * p.radius[k].powi(3));
    let first = rho(0);
    (0..p.len())
        .all(|k| (rho(k) - first).abs() <= 1e-12 * first)
        .then_some(first)
}

/// Particle indices in id order (the files list particles that way; the
/// MercuryDPM index of a particle is its position in this order).
fn id_order(sim: &Simulation) -> Vec<usize> {
    let p = sim.particles();
    let mut order: Vec<usize> = (0..p.len()).collect();
    order.sort_by_key(|&k| p.id[k]);
    order
}

impl Exporter {
    /// Creates the files in `dir` (made if missing) for frames of `sim`.
    pub fn create(dir: &Path, sim: &Simulation, bx: ExportBox) -> Result<Exporter, ExportError> {
        if sim.particles().is_empty() {
            return Err(ExportError::Unsupported("no particles to export".into()));
        }
        let density = common_density(sim).ok_or_else(|| {
            ExportError::Unsupported(
                "the particles have different densities: MercuryDPM .data holds no masses".into(),
            )
        })?;
        let plain = dir.join("plain");
        std::fs::create_dir_all(&plain).map_err(|source| ExportError::Io {
            path: plain,
            source,
        })?;
        Ok(Exporter {
            dir: dir.to_path_buf(),
            bx,
            dt: sim.dt(),
            density,
            atoms: Out::create(dir.join("dump.atoms"))?,
            local: Out::create(dir.join("dump.contacts"))?,
            data: Out::create(dir.join("run.data"))?,
            fstat: Out::create(dir.join("run.fstat"))?,
            frames: 0,
        })
    }

    /// Writes the simulation's current state as one more frame of each format.
    pub fn write_frame(&mut self, sim: &Simulation) -> Result<(), ExportError> {
        let p = sim.particles();
        let order = id_order(sim);
        let mut index = vec![0usize; p.len()];
        for (i, &k) in order.iter().enumerate() {
            index[k] = i;
        }
        // (contact, partner particle); wall contacts are refused
        let mut contacts = Vec::new();
        let mut wall = false;
        sim.for_each_contact(|c| match c.partner {
            ContactPartner::Particle(i) => contacts.push((c, i)),
            ContactPartner::Wall(_) => wall = true,
        });
        if wall {
            return Err(ExportError::Unsupported(
                "wall contacts: a LAMMPS local dump cannot list them".into(),
            ));
        }
        let step = sim.step_count();
        let t = sim.time();
        let (lo, hi) = (self.bx.lo, self.bx.hi);
        let bounds = |pp: &str| {
            format!(
                "ITEM: BOX BOUNDS {pp}\n{} {}\n{} {}\n{} {}\n",
                lo[0], hi[0], lo[1], hi[1], lo[2], hi[2]
            )
        };
        let flags = self
            .bx
            .periodic
            .iter()
            .map(|&b| if b { "pp" } else { "ff" })
            .collect::<Vec<_>>()
            .join(" ");
        let ty = |k: usize| if p.kind[k] == Kind::Fixed { 2 } else { 1 };

        // LAMMPS: atoms, then the contacts with the force and couple on id1
        let mut s = format!(
            "ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n{}\n{}",
            p.len(),
            bounds(&flags)
        );
        s.push_str("ITEM: ATOMS id type x y z vx vy vz radius mass omegax omegay omegaz\n");
        for &k in &order {
            s.push_str(&format!(
                "{} {} {} {} {} {} {}\n",
                p.id[k] + 1,
                ty(k),
                v3(p.pos[k]),
                v3(p.vel[k]),
                p.radius[k],
                p.mass[k],
                v3(p.omega[k]),
            ));
        }
        self.atoms.write(&s)?;
        let mut s = format!(
            "ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ENTRIES\n{}\n{}",
            contacts.len(),
            bounds(&flags)
        );
        s.push_str("ITEM: ENTRIES c_ids[1] c_ids[2] c_f[1] c_f[2] c_f[3] c_m[1] c_m[2] c_m[3]\n");
        for &(ref c, i) in &contacts {
            s.push_str(&format!(
                "{} {} {} {}\n",
                p.id[c.p] + 1,
                p.id[i] + 1,
                v3(c.force_on_p),
                v3(c.couple_on_p)
            ));
        }
        self.local.write(&s)?;

        // MercuryDPM: particles by index, each contact from every free side
        let mut s = format!("{} {t} {} {}\n", p.len(), v3(lo.into()), v3(hi.into()));
        for &k in &order {
            s.push_str(&format!(
                "{} {} {} 0 0 0 {} {}\n",
                v3(p.pos[k]),
                v3(p.vel[k]),
                p.radius[k],
                v3(p.omega[k]),
                ty(k) - 1
            ));
        }
        self.data.write(&s)?;
        let (rmin, rmax) = p
            .radius
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(a, b), &r| (a.min(r), b.max(r)));
        let mut s = format!(
            "# {t} 1\n# {} {}\n# {rmin} {rmax} 0 0 0 0\n",
            v3(lo.into()),
            v3(hi.into())
        );
        for &(ref c, i) in &contacts {
            let line = |a: usize, b: usize, sign: f64, c: &ContactView| {
                // the normal from j (b) to i (a) and the force on i
                let n = sign * c.normal;
                let f = sign * c.force_on_p;
                let f_n = f.dot(n);
                let ft = f - f_n * n;
                let f_t = ft.length();
                let tdir = if f_t > 0.0 { ft / f_t } else { DVec3::ZERO };
                format!(
                    "{t} {} {} {} {} {} {f_n} {f_t} {} {}\n",
                    index[a],
                    index[b],
                    v3(c.contact_point),
                    c.delta,
                    c.history.sliding.length(),
                    v3(n),
                    v3(tdir)
                )
            };
            if p.kind[c.p] == Kind::Free {
                s.push_str(&line(c.p, i, 1.0, c));
            }
            if p.kind[i] == Kind::Free {
                s.push_str(&line(i, c.p, -1.0, c));
            }
        }
        self.fstat.write(&s)?;

        // plain CSV: one particle file and one contact file per frame
        let mut s = format!(
            "# time = {t}\n# timestep = {step}\n# box = {} {} {} {} {} {}\n# periodic = {}\n",
            lo[0],
            hi[0],
            lo[1],
            hi[1],
            lo[2],
            hi[2],
            self.periodic_axes().join(" ")
        );
        s.push_str("id,type,x,y,z,vx,vy,vz,radius,mass,omegax,omegay,omegaz,fixed\n");
        for &k in &order {
            s.push_str(&format!(
                "{},{},{},{},{},{},{},{}\n",
                p.id[k] + 1,
                ty(k),
                csv3(p.pos[k]),
                csv3(p.vel[k]),
                p.radius[k],
                p.mass[k],
                csv3(p.omega[k]),
                u8::from(p.kind[k] == Kind::Fixed)
            ));
        }
        write_file(
            &self.dir.join("plain").join(format!("particles_{step}.csv")),
            &s,
        )?;
        let mut s = String::from("id1,id2,fx,fy,fz,cx,cy,cz,tx,ty,tz\n");
        for &(ref c, i) in &contacts {
            s.push_str(&format!(
                "{},{},{},{},{}\n",
                p.id[c.p] + 1,
                p.id[i] + 1,
                csv3(c.force_on_p),
                csv3(c.contact_point),
                csv3(c.couple_on_p)
            ));
        }
        write_file(
            &self.dir.join("plain").join(format!("contacts_{step}.csv")),
            &s,
        )?;
        self.frames += 1;
        Ok(())
    }

    /// Names of the periodic axes.
    fn periodic_axes(&self) -> Vec<&'static str> {
        ["x", "y", "z"]
            .into_iter()
            .zip(self.bx.periodic)
            .filter_map(|(a, p)| p.then_some(a))
            .collect()
    }

    /// Frames written so far.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// Flushes the files, writes the mapping files and returns how to read
    /// each format back.
    pub fn finish(self) -> Result<Vec<Exported>, ExportError> {
        let periodic = self
            .periodic_axes()
            .iter()
            .map(|a| format!("\"{a}\""))
            .collect::<Vec<_>>()
            .join(", ");
        let lammps = format!(
            "# granum cg --lammps dump.atoms dump.contacts --mapping lammps.toml\n\
             [time]\ndt = {}\n[particles]\nfixed_types = [2]\n\
             [contacts]\nid1 = \"c_ids[1]\"\nid2 = \"c_ids[2]\"\n\
             fx = \"c_f[1]\"\nfy = \"c_f[2]\"\nfz = \"c_f[3]\"\n\
             tx = \"c_m[1]\"\nty = \"c_m[2]\"\ntz = \"c_m[3]\"\n",
            self.dt
        );
        let mercury = format!(
            "# granum cg --mercury run.data run.fstat --mapping mercury.toml\n\
             [particles]\nfixed_types = [1]\ndensity = {}\n[box]\nperiodic = [{periodic}]\n",
            self.density
        );
        let plain = "# granum cg --plain plain --mapping plain.toml\n".to_string();
        let dir = self.dir.clone();
        for o in [self.atoms, self.local, self.data, self.fstat] {
            o.finish()?;
        }
        let mut out = Vec::new();
        for (format, text, source) in [
            (
                "lammps",
                lammps,
                Source::lammps(dir.join("dump.atoms"), Some(dir.join("dump.contacts"))),
            ),
            (
                "mercury",
                mercury,
                Source::mercury(dir.join("run.data"), Some(dir.join("run.fstat"))),
            ),
            ("plain", plain, Source::PlainDir(dir.join("plain"))),
        ] {
            let path = dir.join(format!("{format}.toml"));
            write_file(&path, &text)?;
            let mapping = Mapping::from_toml_str(&text, &path)?;
            out.push(Exported {
                format,
                source,
                mapping,
            });
        }
        Ok(out)
    }
}
