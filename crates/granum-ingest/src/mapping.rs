//! The mapping file: which columns and types mean what when the files alone
//! cannot say (docs/formats.md, "Mapping file").
//!
//! Every key is optional. Column keys take one column name or a list of
//! names whose values are summed (`fx = ["c_pl[1]", "c_pl[4]"]`: normal plus
//! tangential force). A name of the form `#3` means the 3rd column (1-based),
//! for files whose header names no columns.

use std::collections::BTreeMap;
use std::path::Path;

use serde::Deserialize;

use crate::error::IngestError;

/// One column, or several whose values are summed.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(untagged)]
pub enum ColumnSpec {
    /// A single column.
    One(String),
    /// Several columns, summed.
    Sum(Vec<String>),
}

impl ColumnSpec {
    /// The column names.
    pub fn names(&self) -> Vec<&str> {
        match self {
            ColumnSpec::One(s) => vec![s.as_str()],
            ColumnSpec::Sum(v) => v.iter().map(|s| s.as_str()).collect(),
        }
    }

    /// `a + b` as a sum of columns.
    fn plus(self, other: ColumnSpec) -> ColumnSpec {
        let mut v: Vec<String> = self.names().iter().map(|s| s.to_string()).collect();
        v.extend(other.names().iter().map(|s| s.to_string()));
        ColumnSpec::Sum(v)
    }
}

impl From<&str> for ColumnSpec {
    fn from(s: &str) -> Self {
        ColumnSpec::One(s.to_string())
    }
}

/// What to do with a frame of one file that has no partner (same timestep or
/// time) in the other file.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Unmatched {
    /// Stop with an error naming both files (the default).
    #[default]
    Error,
    /// Skip the unmatched frame.
    Skip,
}

/// Which body the force columns of a contact act on.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ForceOn {
    /// The force acts on the first atom of the row (LAMMPS `compute
    /// pair/local` fx fy fz, LIGGGHTS `compute pair/gran/local` force).
    #[default]
    First,
    /// The force acts on the second atom (the reader negates it; couple
    /// and torque columns still refer to the first atom).
    Second,
}

/// `[time]`: how timesteps become times.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TimeMap {
    /// Time per timestep: time = timestep × dt when the dump has no
    /// `ITEM: TIME` (LAMMPS, LIGGGHTS, plain files with a timestep only).
    pub dt: Option<f64>,
}

/// `[particles]`: the per-particle columns.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ParticleMap {
    /// Atom id (default `id`).
    pub id: Option<ColumnSpec>,
    /// Atom type (default `type`).
    #[serde(rename = "type")]
    pub type_: Option<ColumnSpec>,
    /// Position x (default `x`, else `xu`, else scaled `xs`).
    pub x: Option<ColumnSpec>,
    /// Position y.
    pub y: Option<ColumnSpec>,
    /// Position z.
    pub z: Option<ColumnSpec>,
    /// Whether the position columns are box-scaled (fractional); default:
    /// only when the columns found are `xs ys zs`.
    pub scaled: Option<bool>,
    /// Velocity x (default `vx`).
    pub vx: Option<ColumnSpec>,
    /// Velocity y.
    pub vy: Option<ColumnSpec>,
    /// Velocity z.
    pub vz: Option<ColumnSpec>,
    /// Radius (default `radius`, else half of `diameter`).
    pub radius: Option<ColumnSpec>,
    /// Diameter, when the file has no radius.
    pub diameter: Option<ColumnSpec>,
    /// Mass (default `mass`; without it the mass is 4/3 π ρ R³ from
    /// `density`).
    pub mass: Option<ColumnSpec>,
    /// Angular velocity x (default `omegax`); read and passed on in
    /// [`crate::Frame::omega`], not used by the coarse-grainer.
    pub omegax: Option<ColumnSpec>,
    /// Angular velocity y.
    pub omegay: Option<ColumnSpec>,
    /// Angular velocity z.
    pub omegaz: Option<ColumnSpec>,
    /// Torque x (no default: without torque columns the torque is summed
    /// from the frame's contacts).
    pub tqx: Option<ColumnSpec>,
    /// Torque y.
    pub tqy: Option<ColumnSpec>,
    /// Torque z.
    pub tqz: Option<ColumnSpec>,
    /// Particle density ρ_p, used for the mass when no mass column is read.
    pub density: Option<f64>,
    /// Density per atom type (keys are the type numbers), overriding
    /// `density`.
    pub density_by_type: BTreeMap<String, f64>,
    /// Atom types that are fixed (wall) particles.
    pub fixed_types: Vec<i64>,
    /// A column that marks fixed particles: nonzero means fixed (e.g. a
    /// `v_` variable that is 1 in the wall group).
    pub fixed_column: Option<String>,
    /// Inclusive id ranges of fixed particles, `[[first, last], ...]`
    /// (MercuryDPM, whose ids are the particle's position in the frame).
    pub fixed_ids: Vec<[u64; 2]>,
}

/// `[contacts.lammps]`: column names derived from a LAMMPS
/// `compute property/local patom1 patom2` and a `compute pair/local`.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LammpsLocal {
    /// ID of the `compute property/local patom1 patom2`.
    pub ids: String,
    /// ID of the `compute pair/local`.
    pub pair: String,
    /// The values given to `compute pair/local`, in order
    /// (e.g. `["fx", "fy", "fz", "p1", "p2", "p3"]`).
    pub values: Vec<String>,
    /// The pair style family: `granular` (pair_style granular: p1–p3
    /// tangential force on I, p5–p7 rolling pseudo-force, p9 twisting torque;
    /// the default) or `gran` (pair_style gran/*: p1–p3 tangential force on
    /// I, p5+ are velocities and are not used).
    #[serde(default = "default_lammps_style")]
    pub style: String,
}

fn default_lammps_style() -> String {
    "granular".to_string()
}

/// `[contacts.liggghts]`: column names derived from a LIGGGHTS
/// `compute pair/gran/local` (3.x layout).
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LiggghtsLocal {
    /// ID of the compute.
    pub compute: String,
    /// The keywords given to the compute (`pos`, `vel`, `id`, `force`,
    /// `force_normal`, `force_tangential`, `torque`, `history`,
    /// `contactArea`, `delta`, `heatFlux`); empty means the compute's default
    /// set (pos vel id force torque history contactArea).
    #[serde(default)]
    pub keywords: Vec<String>,
    /// Number of history values (needed when `history` is output).
    #[serde(default)]
    pub history_values: Option<usize>,
}

/// `[contacts]`: the per-contact columns.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ContactMap {
    /// Id of the first atom (default `id1`).
    pub id1: Option<ColumnSpec>,
    /// Id of the second atom (default `id2`).
    pub id2: Option<ColumnSpec>,
    /// Force x (default `fx`).
    pub fx: Option<ColumnSpec>,
    /// Force y.
    pub fy: Option<ColumnSpec>,
    /// Force z.
    pub fz: Option<ColumnSpec>,
    /// Which atom the force acts on (default: the first).
    pub force_on: ForceOn,
    /// Contact point x (default `cx`; computed from the geometry when
    /// absent).
    pub cx: Option<ColumnSpec>,
    /// Contact point y.
    pub cy: Option<ColumnSpec>,
    /// Contact point z.
    pub cz: Option<ColumnSpec>,
    /// Pure couple (rolling + torsion) on the first atom, x (default `tx`).
    pub tx: Option<ColumnSpec>,
    /// Couple y.
    pub ty: Option<ColumnSpec>,
    /// Couple z.
    pub tz: Option<ColumnSpec>,
    /// Total torque on the first atom from this contact (lever arm × force
    /// + couple, LIGGGHTS `torque`), x; the couple is recovered from it.
    pub torque_x: Option<ColumnSpec>,
    /// Total torque y.
    pub torque_y: Option<ColumnSpec>,
    /// Total torque z.
    pub torque_z: Option<ColumnSpec>,
    /// LAMMPS pair granular rolling pseudo-force f_r, x (`compute
    /// pair/local` p5); couple on I = R_eff n × f_r + τ_twist n.
    pub roll_fx: Option<ColumnSpec>,
    /// Rolling pseudo-force y (p6).
    pub roll_fy: Option<ColumnSpec>,
    /// Rolling pseudo-force z (p7).
    pub roll_fz: Option<ColumnSpec>,
    /// LAMMPS pair granular twisting torque magnitude about n (p9).
    pub twist: Option<ColumnSpec>,
    /// Keep rows whose force and couple are exactly zero (default: drop
    /// them, they carry no stress; `compute pair/local` lists every pair in
    /// the force cutoff).
    pub keep_zero: bool,
    /// Fill the keys above from LAMMPS compute IDs.
    pub lammps: Option<LammpsLocal>,
    /// Fill the keys above from a LIGGGHTS compute ID.
    pub liggghts: Option<LiggghtsLocal>,
}

/// `[box]`: box information the files lack (MercuryDPM and plain files do
/// not say which directions are periodic).
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BoxMap {
    /// Periodic directions, e.g. `["y"]`; overrides the file's flags.
    pub periodic: Option<Vec<String>>,
    /// Lower corner, overriding the file's.
    pub lo: Option<[f64; 3]>,
    /// Upper corner, overriding the file's.
    pub hi: Option<[f64; 3]>,
    /// Tilt factors `[xy, xz, yz]`, overriding the file's.
    pub tilt: Option<[f64; 3]>,
}

/// `[frames]`: frame matching.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FrameMap {
    /// What to do with a frame that has no partner in the other file.
    pub unmatched: Unmatched,
    /// Relative tolerance when frames are matched by time (MercuryDPM);
    /// default 1e-9.
    pub time_tolerance: Option<f64>,
}

/// The whole mapping file.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Mapping {
    /// `[time]`.
    pub time: TimeMap,
    /// `[particles]`.
    pub particles: ParticleMap,
    /// `[contacts]`.
    pub contacts: ContactMap,
    /// `[box]`.
    #[serde(rename = "box")]
    pub box_: BoxMap,
    /// `[frames]`.
    pub frames: FrameMap,
}

impl Mapping {
    /// Parses a mapping from TOML text; `file` names it in errors.
    pub fn from_toml_str(text: &str, file: &Path) -> Result<Mapping, IngestError> {
        let mut m: Mapping = toml::from_str(text).map_err(|e| {
            let mut err = IngestError::new(format!("invalid mapping: {}", e.message()))
                .in_file(file)
                .expected("a TOML mapping as described in docs/formats.md");
            if let Some(span) = e.span() {
                let line = text[..span.start.min(text.len())].matches('\n').count() as u64 + 1;
                err = err.at_line(line);
            }
            err
        })?;
        m.expand_helpers().map_err(|e| e.in_file(file))?;
        m.validate().map_err(|e| e.in_file(file))?;
        Ok(m)
    }

    /// Reads and parses a mapping file.
    pub fn from_toml_file(path: &Path) -> Result<Mapping, IngestError> {
        let text = std::fs::read_to_string(path).map_err(|e| IngestError::io(path, e))?;
        Mapping::from_toml_str(&text, path)
    }

    /// Fills the generic contact keys from `[contacts.lammps]` or
    /// `[contacts.liggghts]`; keys set explicitly win. Called by the parsers
    /// and by [`crate::open`]; idempotent.
    pub fn expand_helpers(&mut self) -> Result<(), IngestError> {
        if let Some(l) = self.contacts.lammps.clone() {
            self.expand_lammps(&l)?;
        }
        if let Some(l) = self.contacts.liggghts.clone() {
            self.expand_liggghts(&l)?;
        }
        Ok(())
    }

    fn expand_lammps(&mut self, l: &LammpsLocal) -> Result<(), IngestError> {
        let bad = |msg: String| {
            IngestError::new(msg).expected(
                "contacts.lammps.values as given to compute pair/local, e.g. \
                 [\"fx\", \"fy\", \"fz\", \"p1\", \"p2\", \"p3\"]",
            )
        };
        let granular = match l.style.as_str() {
            "granular" => true,
            "gran" => false,
            s => {
                return Err(
                    IngestError::new(format!("contacts.lammps.style '{s}' is not known")).expected(
                        "\"granular\" (pair_style granular) or \"gran\" (pair_style gran/*)",
                    ),
                )
            }
        };
        let col = |k: usize| -> ColumnSpec {
            if l.values.len() == 1 {
                ColumnSpec::One(format!("c_{}", l.pair))
            } else {
                ColumnSpec::One(format!("c_{}[{}]", l.pair, k + 1))
            }
        };
        let pos = |name: &str| l.values.iter().position(|v| v == name);
        let c = &mut self.contacts;
        c.id1
            .get_or_insert_with(|| ColumnSpec::One(format!("c_{}[1]", l.ids)));
        c.id2
            .get_or_insert_with(|| ColumnSpec::One(format!("c_{}[2]", l.ids)));
        let (Some(ix), Some(iy), Some(iz)) = (pos("fx"), pos("fy"), pos("fz")) else {
            return Err(bad(
                "contacts.lammps.values lacks fx, fy or fz (the normal force on the first atom)"
                    .to_string(),
            ));
        };
        let mut f = [col(ix), col(iy), col(iz)];
        if let (Some(a), Some(b), Some(cc)) = (pos("p1"), pos("p2"), pos("p3")) {
            // p1..p3: tangential force on I (the first atom), both families.
            let t = [col(a), col(b), col(cc)];
            for (fk, tk) in f.iter_mut().zip(t) {
                *fk = fk.clone().plus(tk);
            }
        }
        let [fx, fy, fz] = f;
        c.fx.get_or_insert(fx);
        c.fy.get_or_insert(fy);
        c.fz.get_or_insert(fz);
        if granular {
            if let (Some(a), Some(b), Some(cc)) = (pos("p5"), pos("p6"), pos("p7")) {
                c.roll_fx.get_or_insert(col(a));
                c.roll_fy.get_or_insert(col(b));
                c.roll_fz.get_or_insert(col(cc));
            }
            if let Some(a) = pos("p9") {
                c.twist.get_or_insert(col(a));
            }
        }
        Ok(())
    }

    fn expand_liggghts(&mut self, l: &LiggghtsLocal) -> Result<(), IngestError> {
        const DEFAULT: [&str; 7] = [
            "pos",
            "vel",
            "id",
            "force",
            "torque",
            "history",
            "contactArea",
        ];
        // The compute writes its groups in this fixed order, whatever the
        // order of the keywords (compute_pair_gran_local.cpp, add_pair).
        const ORDER: [(&str, usize); 11] = [
            ("pos", 6),
            ("vel", 6),
            ("id", 3),
            ("force", 3),
            ("force_normal", 3),
            ("force_tangential", 3),
            ("torque", 3),
            ("history", 0),
            ("contactArea", 1),
            ("delta", 1),
            ("heatFlux", 1),
        ];
        let kws: Vec<&str> = if l.keywords.is_empty() {
            DEFAULT.to_vec()
        } else {
            l.keywords.iter().map(|s| s.as_str()).collect()
        };
        for k in &kws {
            if *k == "contactPoint" || *k == "ms_id" {
                return Err(IngestError::new(format!(
                    "contacts.liggghts.keywords: the column position of '{k}' differs between \
                     LIGGGHTS versions"
                ))
                .expected("contacts.cx/cy/cz (or the other keys) set to explicit columns"));
            }
            if !ORDER.iter().any(|(n, _)| n == k) {
                return Err(IngestError::new(format!(
                    "contacts.liggghts.keywords: '{k}' is not a compute pair/gran/local keyword"
                ))
                .expected(
                    "pos, vel, id, force, force_normal, force_tangential, torque, history, \
                     contactArea, delta or heatFlux",
                ));
            }
        }
        let mut start = BTreeMap::new();
        let mut at = 1usize;
        for (name, width) in ORDER {
            if kws.contains(&name) {
                let w = if name == "history" {
                    l.history_values.ok_or_else(|| {
                        IngestError::new(
                            "contacts.liggghts: 'history' is output but its width is unknown",
                        )
                        .expected(
                            "contacts.liggghts.history_values (e.g. 3 for tangential history)",
                        )
                    })?
                } else {
                    width
                };
                start.insert(name, at);
                at += w;
            }
        }
        let col = |k: usize| ColumnSpec::One(format!("c_{}[{}]", l.compute, k));
        let c = &mut self.contacts;
        let Some(&id) = start.get("id") else {
            return Err(IngestError::new("contacts.liggghts.keywords lacks 'id'")
                .expected("'id' among the keywords (the two atom ids)"));
        };
        c.id1.get_or_insert(col(id));
        c.id2.get_or_insert(col(id + 1));
        if let Some(&f) = start.get("force") {
            c.fx.get_or_insert(col(f));
            c.fy.get_or_insert(col(f + 1));
            c.fz.get_or_insert(col(f + 2));
        } else if let (Some(&n), Some(&t)) =
            (start.get("force_normal"), start.get("force_tangential"))
        {
            c.fx.get_or_insert(col(n).plus(col(t)));
            c.fy.get_or_insert(col(n + 1).plus(col(t + 1)));
            c.fz.get_or_insert(col(n + 2).plus(col(t + 2)));
        } else {
            return Err(IngestError::new("contacts.liggghts.keywords lacks 'force'")
                .expected("'force' (or both 'force_normal' and 'force_tangential')"));
        }
        if let Some(&t) = start.get("torque") {
            c.torque_x.get_or_insert(col(t));
            c.torque_y.get_or_insert(col(t + 1));
            c.torque_z.get_or_insert(col(t + 2));
        }
        Ok(())
    }

    /// Checks the keys against each other.
    pub fn validate(&self) -> Result<(), IngestError> {
        let c = &self.contacts;
        let groups: [(&str, [&Option<ColumnSpec>; 3]); 5] = [
            ("contacts.cx/cy/cz", [&c.cx, &c.cy, &c.cz]),
            ("contacts.tx/ty/tz", [&c.tx, &c.ty, &c.tz]),
            (
                "contacts.torque_x/y/z",
                [&c.torque_x, &c.torque_y, &c.torque_z],
            ),
            (
                "contacts.roll_fx/fy/fz",
                [&c.roll_fx, &c.roll_fy, &c.roll_fz],
            ),
            (
                "particles.tqx/tqy/tqz",
                [
                    &self.particles.tqx,
                    &self.particles.tqy,
                    &self.particles.tqz,
                ],
            ),
        ];
        for (name, g) in groups {
            let n = g.iter().filter(|x| x.is_some()).count();
            if n != 0 && n != 3 {
                return Err(IngestError::new(format!("{name}: only {n} of 3 keys set"))
                    .expected("all three components or none"));
            }
        }
        let couples = [
            c.tx.is_some(),
            c.torque_x.is_some(),
            c.roll_fx.is_some() || c.twist.is_some(),
        ]
        .iter()
        .filter(|&&b| b)
        .count();
        if couples > 1 {
            return Err(
                IngestError::new("contacts: more than one way to give the couple is set")
                    .expected("one of tx/ty/tz, torque_x/y/z, or roll_fx/fy/fz + twist"),
            );
        }
        if let Some(p) = &self.box_.periodic {
            for d in p {
                if !matches!(d.as_str(), "x" | "y" | "z") {
                    return Err(IngestError::new(format!(
                        "box.periodic: '{d}' is not a direction"
                    ))
                    .expected("a list of \"x\", \"y\", \"z\""));
                }
            }
        }
        for k in self.particles.density_by_type.keys() {
            if k.parse::<i64>().is_err() {
                return Err(IngestError::new(format!(
                    "particles.density_by_type: key '{k}' is not an atom type"
                ))
                .expected("integer type numbers as keys, e.g. \"1\" = 1.9"));
            }
        }
        if let Some(d) = self.particles.density {
            if !(d > 0.0 && d.is_finite()) {
                return Err(IngestError::new(format!("particles.density = {d}"))
                    .expected("a positive density"));
            }
        }
        if let Some(dt) = self.time.dt {
            if !(dt > 0.0 && dt.is_finite()) {
                return Err(IngestError::new(format!("time.dt = {dt}"))
                    .expected("a positive time per timestep"));
            }
        }
        Ok(())
    }

    /// The density for an atom type, if any is set.
    pub(crate) fn density_for(&self, type_: i64) -> Option<f64> {
        self.particles
            .density_by_type
            .get(&type_.to_string())
            .copied()
            .or(self.particles.density)
    }

    /// Whether `dir` (0, 1, 2) is set periodic by `[box] periodic`, if set.
    pub(crate) fn periodic_override(&self) -> Option<[bool; 3]> {
        self.box_.periodic.as_ref().map(|p| {
            let mut f = [false; 3];
            for d in p {
                match d.as_str() {
                    "x" => f[0] = true,
                    "y" => f[1] = true,
                    "z" => f[2] = true,
                    _ => {}
                }
            }
            f
        })
    }
}

/// What a mapped field means and which key sets it; used in error messages.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Field {
    /// The mapping key, e.g. `contacts.fx`.
    pub key: &'static str,
    /// What the column holds, e.g. "the x force on the first atom".
    pub what: &'static str,
}

impl Field {
    /// "the x force on the first atom (mapping key contacts.fx)".
    pub fn expected(&self) -> String {
        format!("{} (mapping key {})", self.what, self.key)
    }
}

macro_rules! fields {
    ($($name:ident = $key:literal, $what:literal;)*) => {
        $(pub(crate) const $name: Field = Field { key: $key, what: $what };)*
    };
}

/// The fields, by name.
pub(crate) mod field {
    use super::Field;
    fields! {
        P_ID = "particles.id", "the atom id (an integer)";
        P_TYPE = "particles.type", "the atom type (an integer)";
        P_X = "particles.x", "the x position";
        P_Y = "particles.y", "the y position";
        P_Z = "particles.z", "the z position";
        P_VX = "particles.vx", "the x velocity";
        P_VY = "particles.vy", "the y velocity";
        P_VZ = "particles.vz", "the z velocity";
        P_RADIUS = "particles.radius", "the particle radius";
        P_DIAMETER = "particles.diameter", "the particle diameter";
        P_MASS = "particles.mass", "the particle mass";
        P_OX = "particles.omegax", "the x angular velocity";
        P_OY = "particles.omegay", "the y angular velocity";
        P_OZ = "particles.omegaz", "the z angular velocity";
        P_TQX = "particles.tqx", "the x torque on the particle";
        P_TQY = "particles.tqy", "the y torque on the particle";
        P_TQZ = "particles.tqz", "the z torque on the particle";
        P_FIXED = "particles.fixed_column", "the fixed-particle flag (nonzero = fixed)";
        C_ID1 = "contacts.id1", "the id of the first atom";
        C_ID2 = "contacts.id2", "the id of the second atom";
        C_FX = "contacts.fx", "the x force on the first atom";
        C_FY = "contacts.fy", "the y force on the first atom";
        C_FZ = "contacts.fz", "the z force on the first atom";
        C_CX = "contacts.cx", "the x coordinate of the contact point";
        C_CY = "contacts.cy", "the y coordinate of the contact point";
        C_CZ = "contacts.cz", "the z coordinate of the contact point";
        C_TX = "contacts.tx", "the x couple on the first atom";
        C_TY = "contacts.ty", "the y couple on the first atom";
        C_TZ = "contacts.tz", "the z couple on the first atom";
        C_TQX = "contacts.torque_x", "the x torque on the first atom from this contact";
        C_TQY = "contacts.torque_y", "the y torque on the first atom from this contact";
        C_TQZ = "contacts.torque_z", "the z torque on the first atom from this contact";
        C_RX = "contacts.roll_fx", "the x rolling pseudo-force (compute pair/local p5)";
        C_RY = "contacts.roll_fy", "the y rolling pseudo-force (compute pair/local p6)";
        C_RZ = "contacts.roll_fz", "the z rolling pseudo-force (compute pair/local p7)";
        C_TWIST = "contacts.twist", "the twisting torque magnitude (compute pair/local p9)";
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(s: &str) -> Result<Mapping, IngestError> {
        Mapping::from_toml_str(s, Path::new("map.toml"))
    }

    #[test]
    fn lammps_helper_sums_normal_and_tangential_force() {
        let m = parse(
            r#"
            [contacts.lammps]
            ids = "cids"
            pair = "cpl"
            values = ["fx", "fy", "fz", "p1", "p2", "p3", "p5", "p6", "p7", "p9"]
            "#,
        )
        .unwrap();
        let c = &m.contacts;
        assert_eq!(c.id1, Some("c_cids[1]".into()));
        assert_eq!(
            c.fx,
            Some(ColumnSpec::Sum(vec!["c_cpl[1]".into(), "c_cpl[4]".into()]))
        );
        assert_eq!(c.roll_fz, Some("c_cpl[9]".into()));
        assert_eq!(c.twist, Some("c_cpl[10]".into()));
    }

    #[test]
    fn liggghts_helper_follows_the_fixed_output_order() {
        // keyword order in the command does not matter
        let m = parse(
            r#"
            [contacts.liggghts]
            compute = "cpgl"
            keywords = ["torque", "force", "id", "pos"]
            "#,
        )
        .unwrap();
        let c = &m.contacts;
        // pos 1-6, id 7-9, force 10-12, torque 13-15
        assert_eq!(c.id1, Some("c_cpgl[7]".into()));
        assert_eq!(c.id2, Some("c_cpgl[8]".into()));
        assert_eq!(c.fx, Some("c_cpgl[10]".into()));
        assert_eq!(c.torque_z, Some("c_cpgl[15]".into()));
        // the default set needs the history width
        let e = parse("[contacts.liggghts]\ncompute = \"c\"\n").unwrap_err();
        assert!(e.to_string().contains("history_values"), "{e}");
        let m = parse("[contacts.liggghts]\ncompute = \"c\"\nhistory_values = 3\n").unwrap();
        // pos 1-6 vel 7-12 id 13-15 force 16-18 torque 19-21
        assert_eq!(m.contacts.fx, Some("c_c[16]".into()));
        assert_eq!(m.contacts.torque_x, Some("c_c[19]".into()));
    }

    #[test]
    fn errors_name_the_file_and_line() {
        let e = parse("[particles]\nfixed_types = [2]\nbogus = 1\n").unwrap_err();
        let s = e.to_string();
        assert!(s.starts_with("map.toml, line 3:"), "{s}");
        let e = parse("[contacts]\ntx = \"a\"\n").unwrap_err();
        assert!(e.to_string().contains("only 1 of 3"), "{e}");
    }
}
