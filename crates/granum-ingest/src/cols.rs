//! Resolving mapped fields to column positions of a named header, and
//! reading typed values from a row with errors that name the column.
//! Shared by the LAMMPS/LIGGGHTS and the plain CSV readers.

use crate::error::{FrameKey, IngestError};
use crate::frame::{CoupleIn, Partner, RawContact, RawParticle, Role};
use crate::mapping::{field, ColumnSpec, Field, ForceOn, Mapping};
use crate::text::tok;

/// Where a header is, for errors.
pub(crate) struct HeaderAt<'a> {
    pub file: &'a std::path::Path,
    pub frame: FrameKey,
    pub line: u64,
    pub names: &'a [String],
}

impl HeaderAt<'_> {
    fn missing(&self, name: &str, f: &Field) -> IngestError {
        IngestError::new("missing")
            .in_file(self.file)
            .in_frame(self.frame)
            .at_line(self.line)
            .in_column(name)
            .expected(format!(
                "{}; the header has: {}",
                f.expected(),
                self.names.join(" ")
            ))
    }
}

/// One mapped field: the positions of its columns (summed) and a label.
#[derive(Clone, Debug)]
pub(crate) struct Col {
    idx: Vec<usize>,
    pub label: String,
    field: Field,
    factor: f64,
}

fn find(names: &[String], name: &str) -> Option<usize> {
    if let Some(k) = name.strip_prefix('#') {
        if let Ok(k) = k.parse::<usize>() {
            return (k >= 1 && k <= names.len()).then(|| k - 1);
        }
    }
    names.iter().position(|n| n == name)
}

impl Col {
    /// Resolves `spec` (or, when unset, the first default that exists).
    /// `Ok(None)`: unset and no default present.
    pub fn resolve(
        spec: Option<&ColumnSpec>,
        defaults: &[&str],
        f: Field,
        at: &HeaderAt<'_>,
    ) -> Result<Option<Col>, IngestError> {
        match spec {
            Some(spec) => {
                let mut idx = Vec::new();
                for name in spec.names() {
                    idx.push(find(at.names, name).ok_or_else(|| at.missing(name, &f))?);
                }
                Ok(Some(Col {
                    idx,
                    label: spec.names().join("+"),
                    field: f,
                    factor: 1.0,
                }))
            }
            None => Ok(defaults.iter().find_map(|d| {
                find(at.names, d).map(|k| Col {
                    idx: vec![k],
                    label: d.to_string(),
                    field: f,
                    factor: 1.0,
                })
            })),
        }
    }

    /// Like [`Col::resolve`], but the field must be present.
    pub fn require(
        spec: Option<&ColumnSpec>,
        defaults: &[&str],
        f: Field,
        at: &HeaderAt<'_>,
    ) -> Result<Col, IngestError> {
        Col::resolve(spec, defaults, f, at)?
            .ok_or_else(|| at.missing(defaults.first().copied().unwrap_or(f.key), &f))
    }

    /// Scales the value (a diameter read as a radius).
    pub fn scaled(mut self, factor: f64) -> Col {
        self.factor = factor;
        self
    }

    /// The summed value on a row.
    #[inline]
    pub fn f64(&self, row: &Row<'_>) -> Result<f64, IngestError> {
        let mut v = 0.0;
        for &k in &self.idx {
            let t = tok(row.line, row.spans, k);
            v += t
                .parse::<f64>()
                .map_err(|_| row.bad_value(&self.field, &row.names[k], t, "is not a number"))?;
        }
        Ok(self.factor * v)
    }

    /// An integer value (ids, types); see [`parse_int`].
    pub fn int(&self, row: &Row<'_>) -> Result<i64, IngestError> {
        let k = self.idx[0];
        let t = tok(row.line, row.spans, k);
        parse_int(t).map_err(|why| row.bad_value(&self.field, &row.names[k], t, why))
    }
}

/// Parses an integer written as an integer or as an integral float.
///
/// LAMMPS writes local-dump values with `%g` by default, so ids above
/// 999999 lose digits (`1.23457e+06`); such values are refused rather than
/// misread.
pub(crate) fn parse_int(t: &str) -> Result<i64, &'static str> {
    if let Ok(v) = t.parse::<i64>() {
        return Ok(v);
    }
    let v: f64 = t.parse().map_err(|_| "is not an integer")?;
    if v.fract() != 0.0 || !v.is_finite() {
        return Err("is not an integer");
    }
    let has_exp = t.contains(['e', 'E']);
    if has_exp && v.abs() > 999_999.0 {
        return Err(
            "may have lost digits (written with %g); write ids exactly, e.g. with \
             dump_modify format float %.17g",
        );
    }
    if v.abs() >= 9.007_199_254_740_992e15 {
        return Err("is too large to be an exact integer");
    }
    Ok(v as i64)
}

/// One data row with its location.
pub(crate) struct Row<'a> {
    pub line: &'a str,
    pub spans: &'a [(u32, u32)],
    pub names: &'a [String],
    pub file: &'a std::path::Path,
    pub frame: FrameKey,
    pub line_no: u64,
}

impl Row<'_> {
    fn bad_value(&self, f: &Field, name: &str, value: &str, why: &str) -> IngestError {
        IngestError::new(format!("value '{value}' {why}"))
            .in_file(self.file)
            .in_frame(self.frame)
            .at_line(self.line_no)
            .in_column(name)
            .expected(f.expected())
    }
}

fn vec3(c: &[Col; 3], row: &Row<'_>) -> Result<[f64; 3], IngestError> {
    Ok([c[0].f64(row)?, c[1].f64(row)?, c[2].f64(row)?])
}

fn opt3(
    spec: [Option<&ColumnSpec>; 3],
    defaults: [&str; 3],
    fields: [Field; 3],
    at: &HeaderAt<'_>,
) -> Result<Option<[Col; 3]>, IngestError> {
    let x = Col::resolve(spec[0], &[defaults[0]], fields[0], at)?;
    let y = Col::resolve(spec[1], &[defaults[1]], fields[1], at)?;
    let z = Col::resolve(spec[2], &[defaults[2]], fields[2], at)?;
    match (x, y, z) {
        (Some(x), Some(y), Some(z)) => Ok(Some([x, y, z])),
        (None, None, None) => Ok(None),
        (x, y, _) => {
            let (name, f) = if x.is_none() {
                (defaults[0], fields[0])
            } else if y.is_none() {
                (defaults[1], fields[1])
            } else {
                (defaults[2], fields[2])
            };
            Err(at.missing(name, &f))
        }
    }
}

/// The particle fields of a header.
pub(crate) struct ParticleCols {
    id: Col,
    type_: Option<Col>,
    pos: [Col; 3],
    scaled: bool,
    vel: [Col; 3],
    radius: Option<Col>,
    mass: Option<Col>,
    omega: Option<[Col; 3]>,
    torque: Option<[Col; 3]>,
    fixed: Option<Col>,
    pub radius_label: String,
    pub id_label: String,
}

impl ParticleCols {
    /// Resolves the particle fields; `default_fixed` is a flag column used
    /// when the mapping names none (the plain format's `fixed`).
    pub fn resolve(
        m: &Mapping,
        at: &HeaderAt<'_>,
        default_fixed: Option<&str>,
    ) -> Result<ParticleCols, IngestError> {
        use field::*;
        let p = &m.particles;
        let id = Col::require(p.id.as_ref(), &["id"], P_ID, at)?;
        let type_ = Col::resolve(p.type_.as_ref(), &["type"], P_TYPE, at)?;
        // x, else unwrapped xu, else scaled xs
        let mut scaled = false;
        let pos = if p.x.is_some() || p.y.is_some() || p.z.is_some() {
            [
                Col::require(p.x.as_ref(), &["x"], P_X, at)?,
                Col::require(p.y.as_ref(), &["y"], P_Y, at)?,
                Col::require(p.z.as_ref(), &["z"], P_Z, at)?,
            ]
        } else {
            let mut found = None;
            for (names, s) in [
                (["x", "y", "z"], false),
                (["xu", "yu", "zu"], false),
                (["xs", "ys", "zs"], true),
            ] {
                if names.iter().all(|n| at.names.iter().any(|h| h == n)) {
                    found = Some((names, s));
                    break;
                }
            }
            let (names, s) = found.unwrap_or((["x", "y", "z"], false));
            scaled = s;
            [
                Col::require(None, &[names[0]], P_X, at)?,
                Col::require(None, &[names[1]], P_Y, at)?,
                Col::require(None, &[names[2]], P_Z, at)?,
            ]
        };
        if let Some(s) = p.scaled {
            scaled = s;
        }
        let vel = [
            Col::require(p.vx.as_ref(), &["vx"], P_VX, at)?,
            Col::require(p.vy.as_ref(), &["vy"], P_VY, at)?,
            Col::require(p.vz.as_ref(), &["vz"], P_VZ, at)?,
        ];
        let radius = match (&p.radius, &p.diameter) {
            (Some(r), _) => Some(Col::require(Some(r), &[], P_RADIUS, at)?),
            (None, Some(d)) => Some(Col::require(Some(d), &[], P_DIAMETER, at)?.scaled(0.5)),
            (None, None) => match Col::resolve(None, &["radius"], P_RADIUS, at)? {
                Some(c) => Some(c),
                None => Col::resolve(None, &["diameter"], P_DIAMETER, at)?.map(|c| c.scaled(0.5)),
            },
        };
        let mass = Col::resolve(p.mass.as_ref(), &["mass"], P_MASS, at)?;
        let omega = opt3(
            [p.omegax.as_ref(), p.omegay.as_ref(), p.omegaz.as_ref()],
            ["omegax", "omegay", "omegaz"],
            [P_OX, P_OY, P_OZ],
            at,
        )?;
        let torque = match (&p.tqx, &p.tqy, &p.tqz) {
            (Some(x), Some(y), Some(z)) => Some([
                Col::require(Some(x), &[], P_TQX, at)?,
                Col::require(Some(y), &[], P_TQY, at)?,
                Col::require(Some(z), &[], P_TQZ, at)?,
            ]),
            _ => None,
        };
        let fixed = match &p.fixed_column {
            Some(name) => Some(Col::require(
                Some(&ColumnSpec::One(name.clone())),
                &[],
                P_FIXED,
                at,
            )?),
            None => match default_fixed {
                Some(d) => Col::resolve(None, &[d], P_FIXED, at)?,
                None => None,
            },
        };
        if type_.is_none() && (!p.fixed_types.is_empty() || !p.density_by_type.is_empty()) {
            return Err(at.missing(
                p.type_.as_ref().map(|s| s.names()[0]).unwrap_or("type"),
                &P_TYPE,
            ));
        }
        let radius_label = radius
            .as_ref()
            .map(|c| format!("column '{}'", c.label))
            .unwrap_or_else(|| "none read".to_string());
        let id_label = id.label.clone();
        Ok(ParticleCols {
            id,
            type_,
            pos,
            scaled,
            vel,
            radius,
            mass,
            omega,
            torque,
            fixed,
            radius_label,
            id_label,
        })
    }

    /// Whether torque columns are read.
    pub fn reads_torque(&self) -> bool {
        self.torque.is_some()
    }

    /// Whether angular velocity columns are read.
    pub fn reads_omega(&self) -> bool {
        self.omega.is_some()
    }

    /// Reads one row.
    pub fn row(
        &self,
        row: &Row<'_>,
        m: &Mapping,
        sim_box: &crate::geom::SimBox,
    ) -> Result<RawParticle, IngestError> {
        let id = self.id.int(row)?;
        if id < 0 {
            return Err(IngestError::new(format!("value '{id}' is negative"))
                .in_file(row.file)
                .in_frame(row.frame)
                .at_line(row.line_no)
                .in_column(self.id.label.as_str())
                .expected(field::P_ID.expected()));
        }
        let id = id as u64;
        let type_ = match &self.type_ {
            Some(c) => c.int(row)?,
            None => 0,
        };
        let mut pos = vec3(&self.pos, row)?;
        if self.scaled {
            pos = sim_box.unscale(pos);
        }
        let fixed_flag = match &self.fixed {
            Some(c) => c.f64(row)? != 0.0,
            None => false,
        };
        let role = if fixed_flag || is_fixed(m, id, type_) {
            Role::Fixed
        } else {
            Role::Free
        };
        Ok(RawParticle {
            id,
            type_,
            role,
            pos,
            vel: vec3(&self.vel, row)?,
            radius: match &self.radius {
                Some(c) => c.f64(row)?,
                None => f64::NAN,
            },
            mass: match &self.mass {
                Some(c) => c.f64(row)?,
                None => f64::NAN,
            },
            omega: match &self.omega {
                Some(c) => vec3(c, row)?,
                None => [0.0; 3],
            },
            torque: match &self.torque {
                Some(c) => vec3(c, row)?,
                None => [0.0; 3],
            },
            line: row.line_no,
        })
    }
}

/// Whether the mapping makes a particle fixed by its type or id.
pub(crate) fn is_fixed(m: &Mapping, id: u64, type_: i64) -> bool {
    m.particles.fixed_types.contains(&type_)
        || m.particles
            .fixed_ids
            .iter()
            .any(|&[a, b]| id >= a && id <= b)
}

enum CoupleCols {
    None,
    Pure([Col; 3]),
    Total([Col; 3]),
    Roll([Col; 3], Option<Col>),
}

/// The contact fields of a header.
pub(crate) struct ContactCols {
    id1: Col,
    id2: Col,
    force: [Col; 3],
    sign: f64,
    point: Option<[Col; 3]>,
    couple: CoupleCols,
    pub id1_label: String,
    pub id2_label: String,
}

impl ContactCols {
    pub fn resolve(m: &Mapping, at: &HeaderAt<'_>) -> Result<ContactCols, IngestError> {
        use field::*;
        let c = &m.contacts;
        let id1 = Col::require(c.id1.as_ref(), &["id1"], C_ID1, at)?;
        let id2 = Col::require(c.id2.as_ref(), &["id2"], C_ID2, at)?;
        let force = [
            Col::require(c.fx.as_ref(), &["fx"], C_FX, at)?,
            Col::require(c.fy.as_ref(), &["fy"], C_FY, at)?,
            Col::require(c.fz.as_ref(), &["fz"], C_FZ, at)?,
        ];
        let point = opt3(
            [c.cx.as_ref(), c.cy.as_ref(), c.cz.as_ref()],
            ["cx", "cy", "cz"],
            [C_CX, C_CY, C_CZ],
            at,
        )?;
        let explicit_other = c.torque_x.is_some() || c.roll_fx.is_some() || c.twist.is_some();
        let couple = if c.torque_x.is_some() {
            CoupleCols::Total([
                Col::require(c.torque_x.as_ref(), &[], C_TQX, at)?,
                Col::require(c.torque_y.as_ref(), &[], C_TQY, at)?,
                Col::require(c.torque_z.as_ref(), &[], C_TQZ, at)?,
            ])
        } else if c.roll_fx.is_some() || c.twist.is_some() {
            let roll = match (&c.roll_fx, &c.roll_fy, &c.roll_fz) {
                (Some(x), Some(y), Some(z)) => [
                    Col::require(Some(x), &[], C_RX, at)?,
                    Col::require(Some(y), &[], C_RY, at)?,
                    Col::require(Some(z), &[], C_RZ, at)?,
                ],
                _ => {
                    return Err(at.missing("roll_fx", &C_RX));
                }
            };
            let tw = Col::resolve(c.twist.as_ref(), &[], C_TWIST, at)?;
            CoupleCols::Roll(roll, tw)
        } else if explicit_other {
            CoupleCols::None
        } else {
            match opt3(
                [c.tx.as_ref(), c.ty.as_ref(), c.tz.as_ref()],
                ["tx", "ty", "tz"],
                [C_TX, C_TY, C_TZ],
                at,
            )? {
                Some(t) => CoupleCols::Pure(t),
                None => CoupleCols::None,
            }
        };
        Ok(ContactCols {
            id1_label: id1.label.clone(),
            id2_label: id2.label.clone(),
            id1,
            id2,
            force,
            sign: match c.force_on {
                ForceOn::First => 1.0,
                ForceOn::Second => -1.0,
            },
            point,
            couple,
        })
    }

    /// Reads one row. A negative second id is a wall (−1 is wall 0).
    pub fn row(&self, row: &Row<'_>) -> Result<RawContact, IngestError> {
        let a = self.id1.int(row)?;
        if a < 0 {
            return Err(IngestError::new(format!("value '{a}' is negative"))
                .in_file(row.file)
                .in_frame(row.frame)
                .at_line(row.line_no)
                .in_column(self.id1.label.as_str())
                .expected(field::C_ID1.expected()));
        }
        let b = self.id2.int(row)?;
        let b = if b < 0 {
            Partner::Wall((-b - 1) as u64)
        } else {
            Partner::Particle(b as u64)
        };
        let f = vec3(&self.force, row)?;
        let s = self.sign;
        let couple = match &self.couple {
            CoupleCols::None => CoupleIn::None,
            CoupleCols::Pure(c) => CoupleIn::Pure(vec3(c, row)?),
            CoupleCols::Total(c) => CoupleIn::Total(vec3(c, row)?),
            CoupleCols::Roll(r, t) => CoupleIn::LammpsRoll(
                vec3(r, row)?,
                match t {
                    Some(t) => t.f64(row)?,
                    None => 0.0,
                },
            ),
        };
        Ok(RawContact {
            a: a as u64,
            b,
            force: [s * f[0], s * f[1], s * f[2]],
            couple,
            point: match &self.point {
                Some(c) => Some(vec3(c, row)?),
                None => None,
            },
            normal: None,
            line: row.line_no,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integers_refuse_rounded_floats() {
        assert_eq!(parse_int("12"), Ok(12));
        assert_eq!(parse_int("12.0"), Ok(12));
        assert_eq!(parse_int("1e+03"), Ok(1000));
        assert!(parse_int("1.23457e+06").is_err());
        assert_eq!(parse_int("1234567"), Ok(1234567));
        assert!(parse_int("1.5").is_err());
        assert!(parse_int("x").is_err());
    }
}
