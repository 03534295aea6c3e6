//! Binary encoding of a cell run's state for checkpoints (inside a checksummed,
//! versioned granum-io container).

use crate::cell::{CellState, Stage};
use granum_dem::{DVec3, History, Kind, Particles, SimState};
use granum_io::container::{DecodeError, Decoder, Encoder};

/// Format version of the cell-state payload.
pub const CELL_STATE_VERSION: u32 = 1;

/// Why a cell state did not decode.
#[derive(Debug, thiserror::Error)]
pub enum StateError {
    #[error(transparent)]
    /// The bytes did not decode.
    Decode(#[from] DecodeError),
    #[error("inconsistent state: {0}")]
    /// The bytes decoded but disagree with each other.
    Invalid(String),
}

fn put_vec3s(e: &mut Encoder, v: &[DVec3]) {
    let a: Vec<[f64; 3]> = v.iter().map(|x| x.to_array()).collect();
    e.put_vec3_slice(&a);
}

fn get_vec3s(d: &mut Decoder) -> Result<Vec<DVec3>, DecodeError> {
    Ok(d.get_vec3_vec()?
        .into_iter()
        .map(DVec3::from_array)
        .collect())
}

fn put_hist(e: &mut Encoder, h: &History) {
    for v in [h.sliding, h.rolling, h.torsion] {
        e.put_f64(v.x);
        e.put_f64(v.y);
        e.put_f64(v.z);
    }
}

fn get_hist(d: &mut Decoder) -> Result<History, DecodeError> {
    let mut v = [DVec3::ZERO; 3];
    for x in &mut v {
        *x = DVec3::new(d.get_f64()?, d.get_f64()?, d.get_f64()?);
    }
    Ok(History {
        sliding: v[0],
        rolling: v[1],
        torsion: v[2],
    })
}

/// Appends a cell state.
pub fn encode_cell_state(e: &mut Encoder, s: &CellState) {
    e.put_tag(b"CELL");
    e.put_u8(s.stage.index());
    e.put_usize(s.removed_from_walls);
    e.put_u64_slice(&s.rng);
    let sim = &s.sim;
    e.put_f64(sim.time);
    e.put_u64(sim.step);
    e.put_bool(sim.forces_ready);
    let p = &sim.particles;
    e.put_u32_slice(&p.id);
    put_vec3s(e, &p.pos);
    put_vec3s(e, &p.vel);
    put_vec3s(e, &p.omega);
    put_vec3s(e, &p.force);
    put_vec3s(e, &p.torque);
    e.put_f64_slice(&p.radius);
    e.put_f64_slice(&p.mass);
    let sp: Vec<u32> = p.species.iter().map(|&s| s as u32).collect();
    e.put_u32_slice(&sp);
    let kind: Vec<u32> = p.kind.iter().map(|&k| k as u32).collect();
    e.put_u32_slice(&kind);
    for list in [&sim.pair_history, &sim.wall_history] {
        e.put_usize(list.len());
        for (a, b, h) in list.iter() {
            e.put_u32(*a);
            e.put_u32(*b);
            put_hist(e, h);
        }
    }
}

/// Reads a cell state written by [`encode_cell_state`].
pub fn decode_cell_state(d: &mut Decoder) -> Result<CellState, StateError> {
    d.expect_tag(b"CELL")?;
    let stage = match d.get_u8()? {
        0 => Stage::Walls,
        1 => Stage::Fill,
        2 => Stage::Shear,
        _ => Stage::Done,
    };
    let removed_from_walls = d.get_usize()?;
    let rng_v = d.get_u64_vec()?;
    let mut rng = [0u64; 4];
    for (k, r) in rng.iter_mut().enumerate() {
        *r = *rng_v.get(k).unwrap_or(&0);
    }
    let time = d.get_f64()?;
    let step = d.get_u64()?;
    let forces_ready = d.get_bool()?;
    let id = d.get_u32_vec()?;
    let pos = get_vec3s(d)?;
    let vel = get_vec3s(d)?;
    let omega = get_vec3s(d)?;
    let force = get_vec3s(d)?;
    let torque = get_vec3s(d)?;
    let radius = d.get_f64_vec()?;
    let mass = d.get_f64_vec()?;
    let species: Vec<u16> = d.get_u32_vec()?.into_iter().map(|s| s as u16).collect();
    let kinds = d.get_u32_vec()?;
    let n = id.len();
    let lens = [
        pos.len(),
        vel.len(),
        omega.len(),
        force.len(),
        torque.len(),
        radius.len(),
        mass.len(),
        species.len(),
        kinds.len(),
    ];
    if lens.iter().any(|&l| l != n) {
        return Err(StateError::Invalid(format!(
            "particle arrays of unequal length {lens:?} (expected {n})"
        )));
    }
    let mut p = Particles::new();
    for k in 0..n {
        let kind = if kinds[k] == 1 {
            Kind::Fixed
        } else {
            Kind::Free
        };
        let idx = p.add_with_id(id[k], pos[k], radius[k], mass[k], species[k], kind);
        p.vel[idx] = vel[k];
        p.omega[idx] = omega[k];
        p.force[idx] = force[k];
        p.torque[idx] = torque[k];
    }
    let mut lists = [Vec::new(), Vec::new()];
    for list in &mut lists {
        let m = d.get_usize()?;
        if m > d.remaining() {
            return Err(StateError::Invalid(format!("{m} springs cannot fit")));
        }
        for _ in 0..m {
            let a = d.get_u32()?;
            let b = d.get_u32()?;
            list.push((a, b, get_hist(d)?));
        }
    }
    let [pair_history, wall_history] = lists;
    Ok(CellState {
        stage,
        removed_from_walls,
        rng,
        sim: SimState {
            time,
            step,
            particles: p,
            forces_ready,
            pair_history,
            wall_history,
        },
    })
}

/// A 64-bit digest over the exact bits of every particle's position,
/// velocity and angular velocity (in id order) and every contact spring.
pub fn state_digest(s: &SimState) -> u64 {
    let p = &s.particles;
    let mut order: Vec<usize> = (0..p.len()).collect();
    order.sort_by_key(|&k| p.id[k]);
    let mut e = Encoder::new();
    for &k in &order {
        e.put_u32(p.id[k]);
        for v in [p.pos[k], p.vel[k], p.omega[k]] {
            e.put_f64(v.x);
            e.put_f64(v.y);
            e.put_f64(v.z);
        }
    }
    for list in [&s.pair_history, &s.wall_history] {
        for (a, b, h) in list.iter() {
            e.put_u32(*a);
            e.put_u32(*b);
            put_hist(&mut e, h);
        }
    }
    granum_io::container::crc64(e.as_bytes())
}
