//! LAMMPS data files with `atom_style sphere`, as written by `write_data` and read
//! by `read_data`: a title line, a header (atom and type counts, box bounds,
//! optional tilt), an `Atoms # sphere` section with lines
//! `id type diameter density x y z [ix iy iz]` and an optional `Velocities` section
//! with lines `id vx vy vz wx wy wz`.
//!
//! The reader strips `#` comments, accepts any order of header lines, ignores the
//! `Masses`, `Pair Coeffs` and `PairIJ Coeffs` sections (per-atom masses come from
//! diameter and density in this style) and reports every problem with its line
//! number. The writer prints floats with Rust's shortest round-trip formatting, so
//! writing and reading back gives identical bits.
//!
//! # Example
//!
//! ```
//! use granum_io::lammps::{Atom, LammpsData};
//! let data = LammpsData {
//!     title: "two spheres".into(),
//!     atom_types: 1,
//!     bounds: [[-1.0, 1.0], [0.0, 2.0], [0.0, 3.0]],
//!     tilt: None,
//!     atoms: vec![
//!         Atom { id: 1, atom_type: 1, diameter: 1.0, density: 1.9, position: [0.0, 0.5, 0.5], image: None },
//!         Atom { id: 2, atom_type: 1, diameter: 0.9, density: 1.9, position: [0.0, 1.5, 0.5], image: None },
//!     ],
//!     velocities: None,
//!     ignored_sections: vec![],
//! };
//! let text = data.to_text().unwrap();
//! assert_eq!(LammpsData::parse(&text, "two.data").unwrap(), data);
//! ```

use std::collections::HashSet;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

use crate::container::{self, ContainerError};

/// One atom of an `atom_style sphere` data file.
#[derive(Debug, Clone, PartialEq)]
pub struct Atom {
    /// Atom id (>= 1).
    pub id: u64,
    /// Atom type, 1..=atom_types.
    pub atom_type: u32,
    /// Diameter.
    pub diameter: f64,
    /// Density (mass = density · π/6 · diameter³).
    pub density: f64,
    /// Position.
    pub position: [f64; 3],
    /// Image flags, when the line has them.
    pub image: Option<[i32; 3]>,
}

/// One line of the `Velocities` section.
#[derive(Debug, Clone, PartialEq)]
pub struct Velocity {
    /// Atom id.
    pub id: u64,
    /// Translational velocity.
    pub velocity: [f64; 3],
    /// Angular velocity.
    pub angular_velocity: [f64; 3],
}

/// The contents of a data file.
#[derive(Debug, Clone, PartialEq)]
pub struct LammpsData {
    /// The first line (LAMMPS ignores it).
    pub title: String,
    /// Number of atom types.
    pub atom_types: u32,
    /// `[[xlo, xhi], [ylo, yhi], [zlo, zhi]]`.
    pub bounds: [[f64; 2]; 3],
    /// `xy xz yz` of a triclinic box.
    pub tilt: Option<[f64; 3]>,
    /// Atoms in file order.
    pub atoms: Vec<Atom>,
    /// Velocities in file order, when the file has the section.
    pub velocities: Option<Vec<Velocity>>,
    /// Sections read past without interpretation (`Masses`, …); not written.
    pub ignored_sections: Vec<String>,
}

/// Why a data file could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum LammpsError {
    /// The file could not be read.
    #[error("{}: cannot read: {source}", .path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: io::Error,
    },
    /// The text is not a valid `atom_style sphere` data file.
    #[error("{file}{}: {message}", line_suffix(*.line))]
    Syntax {
        /// The file.
        file: String,
        /// 1-based line (0 = the file as a whole).
        line: usize,
        /// What is wrong and what was expected.
        message: String,
    },
    /// The data cannot be written as a valid file.
    #[error("cannot write LAMMPS data: {0}")]
    Invalid(String),
    /// Writing the file failed (the previous file is intact).
    #[error(transparent)]
    Write(#[from] ContainerError),
}

/// Section keywords of LAMMPS data files (the first line of a section).
const SECTIONS: [&str; 19] = [
    "Atoms",
    "Velocities",
    "Masses",
    "Pair Coeffs",
    "PairIJ Coeffs",
    "Ellipsoids",
    "Lines",
    "Triangles",
    "Bodies",
    "Bonds",
    "Angles",
    "Dihedrals",
    "Impropers",
    "Bond Coeffs",
    "Angle Coeffs",
    "Dihedral Coeffs",
    "Improper Coeffs",
    "BondBond Coeffs",
    "BondAngle Coeffs",
];

fn line_suffix(line: usize) -> String {
    if line > 0 {
        format!(":{line}")
    } else {
        String::new()
    }
}

const IGNORED: [&str; 3] = ["Masses", "Pair Coeffs", "PairIJ Coeffs"];
const ZERO_ONLY: [&str; 17] = [
    "bonds",
    "angles",
    "dihedrals",
    "impropers",
    "bond types",
    "angle types",
    "dihedral types",
    "improper types",
    "extra bond per atom",
    "extra angle per atom",
    "extra dihedral per atom",
    "extra improper per atom",
    "extra special per atom",
    "ellipsoids",
    "lines",
    "triangles",
    "bodies",
];

struct Parser<'a> {
    file: &'a str,
}

impl Parser<'_> {
    fn err(&self, line: usize, message: impl Into<String>) -> LammpsError {
        LammpsError::Syntax {
            file: self.file.to_string(),
            line,
            message: message.into(),
        }
    }

    fn f64(&self, line: usize, tok: &str, what: &str) -> Result<f64, LammpsError> {
        match tok.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(self.err(
                line,
                format!("{what}: expected a finite number, got `{}`", clip(tok)),
            )),
        }
    }

    fn int<T: std::str::FromStr>(
        &self,
        line: usize,
        tok: &str,
        what: &str,
    ) -> Result<T, LammpsError> {
        tok.parse::<T>().map_err(|_| {
            self.err(
                line,
                format!("{what}: expected an integer, got `{}`", clip(tok)),
            )
        })
    }
}

fn clip(s: &str) -> String {
    if s.chars().count() > 40 {
        let mut t: String = s.chars().take(40).collect();
        t.push('…');
        t
    } else {
        s.to_string()
    }
}

/// Splits a line into its content (before `#`) and its comment.
fn split_comment(line: &str) -> (&str, &str) {
    match line.find('#') {
        Some(i) => (line[..i].trim(), line[i + 1..].trim()),
        None => (line.trim(), ""),
    }
}

fn is_section_line(content: &str) -> bool {
    content
        .chars()
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic())
}

impl LammpsData {
    /// Reads a data file.
    pub fn read(path: &Path) -> Result<Self, LammpsError> {
        let text = std::fs::read_to_string(path).map_err(|source| LammpsError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::parse(&text, &path.display().to_string())
    }

    /// Parses a data file's text; `file` names it in errors.
    pub fn parse(text: &str, file: &str) -> Result<Self, LammpsError> {
        let p = Parser { file };
        let lines: Vec<&str> = text.lines().map(|l| l.trim_end_matches('\r')).collect();
        let Some(title) = lines.first() else {
            return Err(p.err(0, "the file is empty; expected a LAMMPS data file"));
        };
        let mut n_atoms: Option<(u64, usize)> = None;
        let mut atom_types: Option<u32> = None;
        let mut bounds = [[-0.5, 0.5]; 3];
        let mut tilt = None;

        // Header: from line 2 up to the first section keyword.
        let mut i = 1;
        while i < lines.len() {
            let ln = i + 1;
            let (content, _) = split_comment(lines[i]);
            if content.is_empty() {
                i += 1;
                continue;
            }
            if is_section_line(content) {
                let name = content.split_whitespace().collect::<Vec<_>>().join(" ");
                if !SECTIONS.contains(&name.as_str()) {
                    return Err(p.err(
                        ln,
                        format!(
                            "unknown header line or section `{}`; expected `N atoms`, \
                             `N atom types`, `lo hi xlo xhi` (y, z), `xy xz yz` or a section \
                             such as `Atoms # sphere`",
                            clip(content)
                        ),
                    ));
                }
                break;
            }
            let toks: Vec<&str> = content.split_whitespace().collect();
            let words = |k: usize| toks[k..].join(" ");
            let kw3 = if toks.len() >= 3 {
                words(3)
            } else {
                String::new()
            };
            let kw2 = if toks.len() >= 2 {
                words(2)
            } else {
                String::new()
            };
            let kw1 = if !toks.is_empty() {
                words(1)
            } else {
                String::new()
            };
            if kw1 == "atoms" && toks.len() == 2 {
                n_atoms = Some((p.int(ln, toks[0], "number of atoms")?, ln));
            } else if kw1 == "atom types" && toks.len() == 3 {
                let t: u32 = p.int(ln, toks[0], "number of atom types")?;
                if t == 0 {
                    return Err(p.err(ln, "0 atom types; expected at least 1"));
                }
                atom_types = Some(t);
            } else if let Some(axis) = ["xlo xhi", "ylo yhi", "zlo zhi"]
                .iter()
                .position(|k| kw2 == *k && toks.len() == 4)
            {
                let lo = p.f64(ln, toks[0], "box lower bound")?;
                let hi = p.f64(ln, toks[1], "box upper bound")?;
                if lo >= hi {
                    return Err(p.err(ln, format!("box bounds {lo} {hi}: expected lo < hi")));
                }
                bounds[axis] = [lo, hi];
            } else if kw3 == "xy xz yz" && toks.len() == 6 {
                tilt = Some([
                    p.f64(ln, toks[0], "tilt xy")?,
                    p.f64(ln, toks[1], "tilt xz")?,
                    p.f64(ln, toks[2], "tilt yz")?,
                ]);
            } else if let Some(k) = ZERO_ONLY.iter().find(|k| kw1 == **k) {
                let n: u64 = p.int(ln, toks[0], k)?;
                if n != 0 {
                    return Err(p.err(
                        ln,
                        format!("{n} {k}: atom_style sphere has none; expected 0 or no such line"),
                    ));
                }
            } else {
                return Err(p.err(
                    ln,
                    format!(
                        "unknown header line `{}`; expected `N atoms`, `N atom types`, \
                         `lo hi xlo xhi` (y, z) or `xy xz yz`",
                        clip(content)
                    ),
                ));
            }
            i += 1;
        }
        let Some((n_atoms, _)) = n_atoms else {
            return Err(p.err(0, "no `N atoms` line in the header"));
        };
        let Some(atom_types) = atom_types else {
            return Err(p.err(0, "no `N atom types` line in the header"));
        };
        if n_atoms > (text.len() as u64) / 14 + 1 {
            // A sphere line has at least 14 bytes; refuse before allocating.
            return Err(p.err(
                0,
                format!("the header says {n_atoms} atoms, more than the file could hold"),
            ));
        }

        let mut atoms: Option<Vec<Atom>> = None;
        let mut velocities: Option<(Vec<Velocity>, usize)> = None;
        let mut ignored = Vec::new();
        while i < lines.len() {
            let ln = i + 1;
            let (content, comment) = split_comment(lines[i]);
            if content.is_empty() {
                i += 1;
                continue;
            }
            let name = content.split_whitespace().collect::<Vec<_>>().join(" ");
            // The section body: every line up to the next keyword line.
            let start = i + 1;
            let mut end = start;
            while end < lines.len() && !is_section_line(split_comment(lines[end]).0) {
                end += 1;
            }
            let body = (start..end).filter_map(|j| {
                let c = split_comment(lines[j]).0;
                (!c.is_empty()).then_some((j + 1, c))
            });
            match name.as_str() {
                "Atoms" => {
                    if atoms.is_some() {
                        return Err(p.err(ln, "a second Atoms section"));
                    }
                    if !comment.is_empty() && comment != "sphere" {
                        return Err(p.err(
                            ln,
                            format!("atom style `{}` is not supported; expected `Atoms # sphere`", clip(comment)),
                        ));
                    }
                    let mut v = Vec::with_capacity(n_atoms as usize);
                    let mut seen = HashSet::with_capacity(n_atoms as usize);
                    for (l, c) in body {
                        let t: Vec<&str> = c.split_whitespace().collect();
                        if t.len() != 7 && t.len() != 10 {
                            return Err(p.err(
                                l,
                                format!(
                                    "{} fields; expected `id type diameter density x y z [ix iy iz]` (7 or 10)",
                                    t.len()
                                ),
                            ));
                        }
                        let id: u64 = p.int(l, t[0], "atom id")?;
                        if id == 0 || !seen.insert(id) {
                            return Err(p.err(
                                l,
                                format!("atom id {id}: expected a unique id >= 1"),
                            ));
                        }
                        let atom_type: u32 = p.int(l, t[1], "atom type")?;
                        if atom_type == 0 || atom_type > atom_types {
                            return Err(p.err(
                                l,
                                format!("atom type {atom_type}: expected 1..={atom_types}"),
                            ));
                        }
                        let diameter = p.f64(l, t[2], "diameter")?;
                        let density = p.f64(l, t[3], "density")?;
                        if diameter < 0.0 || density <= 0.0 {
                            return Err(p.err(
                                l,
                                format!("diameter {diameter}, density {density}: expected diameter >= 0 and density > 0"),
                            ));
                        }
                        let position = [
                            p.f64(l, t[4], "x")?,
                            p.f64(l, t[5], "y")?,
                            p.f64(l, t[6], "z")?,
                        ];
                        let image = if t.len() == 10 {
                            Some([
                                p.int(l, t[7], "image flag ix")?,
                                p.int(l, t[8], "image flag iy")?,
                                p.int(l, t[9], "image flag iz")?,
                            ])
                        } else {
                            None
                        };
                        if v.len() as u64 == n_atoms {
                            return Err(p.err(l, format!("more than the {n_atoms} atoms the header announces")));
                        }
                        v.push(Atom {
                            id,
                            atom_type,
                            diameter,
                            density,
                            position,
                            image,
                        });
                    }
                    if v.len() as u64 != n_atoms {
                        return Err(p.err(
                            ln,
                            format!("the Atoms section has {} lines, the header announces {n_atoms} atoms", v.len()),
                        ));
                    }
                    atoms = Some(v);
                }
                "Velocities" => {
                    if velocities.is_some() {
                        return Err(p.err(ln, "a second Velocities section"));
                    }
                    let mut v = Vec::with_capacity(n_atoms as usize);
                    for (l, c) in body {
                        let t: Vec<&str> = c.split_whitespace().collect();
                        if t.len() != 7 {
                            return Err(p.err(
                                l,
                                format!("{} fields; expected `id vx vy vz wx wy wz` (7)", t.len()),
                            ));
                        }
                        if v.len() as u64 == n_atoms {
                            return Err(p.err(l, format!("more than the {n_atoms} velocities the header announces")));
                        }
                        let f = |k: usize, w: &str| p.f64(l, t[k], w);
                        v.push(Velocity {
                            id: p.int(l, t[0], "atom id")?,
                            velocity: [f(1, "vx")?, f(2, "vy")?, f(3, "vz")?],
                            angular_velocity: [f(4, "wx")?, f(5, "wy")?, f(6, "wz")?],
                        });
                    }
                    velocities = Some((v, ln));
                }
                other if IGNORED.contains(&other) => ignored.push(other.to_string()),
                other => {
                    return Err(p.err(
                        ln,
                        format!(
                            "unsupported section `{}`; expected Atoms, Velocities, Masses, Pair Coeffs or PairIJ Coeffs",
                            clip(other)
                        ),
                    ))
                }
            }
            i = end;
        }
        let Some(atoms) = atoms else {
            return Err(p.err(0, "no Atoms section"));
        };
        let velocities = match velocities {
            None => None,
            Some((v, ln)) => {
                if v.len() != atoms.len() {
                    return Err(p.err(
                        ln,
                        format!(
                            "the Velocities section has {} lines, expected one per atom ({})",
                            v.len(),
                            atoms.len()
                        ),
                    ));
                }
                let ids: HashSet<u64> = atoms.iter().map(|a| a.id).collect();
                let mut seen = HashSet::with_capacity(v.len());
                for vel in &v {
                    if !ids.contains(&vel.id) || !seen.insert(vel.id) {
                        return Err(p.err(
                            ln,
                            format!(
                                "velocity for atom id {}: expected each atom id exactly once",
                                vel.id
                            ),
                        ));
                    }
                }
                Some(v)
            }
        };
        Ok(LammpsData {
            title: title.to_string(),
            atom_types,
            bounds,
            tilt,
            atoms,
            velocities,
            ignored_sections: ignored,
        })
    }

    /// How many atoms each type has; index 0 is type 1.
    pub fn type_counts(&self) -> Vec<usize> {
        let mut c = vec![0; self.atom_types as usize];
        for a in &self.atoms {
            if let Some(slot) = c.get_mut(a.atom_type as usize - 1) {
                *slot += 1;
            }
        }
        c
    }

    /// Velocities in atom order (`atoms[i]`'s velocity and angular velocity), when
    /// the file has them.
    pub fn velocities_in_atom_order(&self) -> Option<Vec<([f64; 3], [f64; 3])>> {
        let v = self.velocities.as_ref()?;
        let by_id: std::collections::HashMap<u64, &Velocity> =
            v.iter().map(|x| (x.id, x)).collect();
        self.atoms
            .iter()
            .map(|a| by_id.get(&a.id).map(|x| (x.velocity, x.angular_velocity)))
            .collect()
    }

    fn check_writable(&self) -> Result<(), LammpsError> {
        let bad = |m: String| Err(LammpsError::Invalid(m));
        if self.title.contains(['\n', '\r']) {
            return bad("the title has a line break".into());
        }
        if self.atom_types == 0 {
            return bad("0 atom types".into());
        }
        for (axis, b) in self.bounds.iter().enumerate() {
            if !(b[0].is_finite() && b[1].is_finite() && b[0] < b[1]) {
                return bad(format!(
                    "box bounds of axis {axis}: {} {} (expected finite lo < hi)",
                    b[0], b[1]
                ));
            }
        }
        if self.tilt.is_some_and(|t| t.iter().any(|x| !x.is_finite())) {
            return bad("non-finite tilt".into());
        }
        let mut ids = HashSet::with_capacity(self.atoms.len());
        for a in &self.atoms {
            let finite = a.position.iter().all(|x| x.is_finite())
                && a.diameter.is_finite()
                && a.density.is_finite();
            if !finite || a.diameter < 0.0 || a.density <= 0.0 {
                return bad(format!("atom {}: non-finite or invalid values", a.id));
            }
            if a.id == 0 || !ids.insert(a.id) {
                return bad(format!("atom id {}: expected unique ids >= 1", a.id));
            }
            if a.atom_type == 0 || a.atom_type > self.atom_types {
                return bad(format!(
                    "atom {}: type {} outside 1..={}",
                    a.id, a.atom_type, self.atom_types
                ));
            }
        }
        if let Some(v) = &self.velocities {
            if v.len() != self.atoms.len() {
                return bad(format!(
                    "{} velocities for {} atoms",
                    v.len(),
                    self.atoms.len()
                ));
            }
            let mut seen = HashSet::with_capacity(v.len());
            for x in v {
                if !ids.contains(&x.id) || !seen.insert(x.id) {
                    return bad(format!(
                        "velocity for atom id {}: expected each atom exactly once",
                        x.id
                    ));
                }
                if x.velocity
                    .iter()
                    .chain(&x.angular_velocity)
                    .any(|c| !c.is_finite())
                {
                    return bad(format!("atom {}: non-finite velocity", x.id));
                }
            }
        }
        Ok(())
    }

    fn write_unchecked(&self, w: &mut dyn Write) -> io::Result<()> {
        let title = if self.title.is_empty() {
            "LAMMPS data file written by granum"
        } else {
            &self.title
        };
        writeln!(w, "{title}\n")?;
        writeln!(w, "{} atoms", self.atoms.len())?;
        writeln!(w, "{} atom types\n", self.atom_types)?;
        for (b, k) in self.bounds.iter().zip(["xlo xhi", "ylo yhi", "zlo zhi"]) {
            writeln!(w, "{:?} {:?} {k}", b[0], b[1])?;
        }
        if let Some(t) = self.tilt {
            writeln!(w, "{:?} {:?} {:?} xy xz yz", t[0], t[1], t[2])?;
        }
        writeln!(w, "\nAtoms # sphere\n")?;
        for a in &self.atoms {
            let [x, y, z] = a.position;
            write!(
                w,
                "{} {} {:?} {:?} {x:?} {y:?} {z:?}",
                a.id, a.atom_type, a.diameter, a.density
            )?;
            if let Some([i, j, k]) = a.image {
                write!(w, " {i} {j} {k}")?;
            }
            writeln!(w)?;
        }
        if let Some(v) = &self.velocities {
            writeln!(w, "\nVelocities\n")?;
            for x in v {
                let [a, b, c] = x.velocity;
                let [d, e, f] = x.angular_velocity;
                writeln!(w, "{} {a:?} {b:?} {c:?} {d:?} {e:?} {f:?}", x.id)?;
            }
        }
        Ok(())
    }

    /// Writes the file to `w` (after checking it would read back).
    pub fn write_to(&self, w: &mut dyn Write) -> Result<(), LammpsError> {
        self.check_writable()?;
        self.write_unchecked(w)
            .map_err(|e| LammpsError::Invalid(format!("write failed: {e}")))
    }

    /// The file as text.
    pub fn to_text(&self) -> Result<String, LammpsError> {
        let mut out = Vec::new();
        self.write_to(&mut out)?;
        String::from_utf8(out).map_err(|_| LammpsError::Invalid("non-UTF-8 title".into()))
    }

    /// Writes the file atomically.
    pub fn write(&self, path: &Path) -> Result<(), LammpsError> {
        self.check_writable()?;
        container::write_file_atomic(path, |w| self.write_unchecked(w))?;
        Ok(())
    }
}
