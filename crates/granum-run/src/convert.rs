//! Particle states between formats: LAMMPS data files and granum checkpoints in,
//! LAMMPS data files and ParaView `.vtu` out.
//!
//! Inputs: a LAMMPS data file (`.data`, `.lmp`, `.lammps`) or a granum checkpoint
//! (`checkpoint.bin`, `stage_*.bin`). Outputs by extension: `.data` (LAMMPS, atom
//! style sphere, type 1 free, type 2 fixed, with velocities) or `.vtu`.

use std::path::{Path, PathBuf};

use granum_dem::Particles;
use granum_io::container::{ContainerError, DecodeError, Decoder};
use granum_io::lammps::{LammpsData, LammpsError};
use granum_io::scenario::{Scenario, ScenarioError};

use crate::checkpoint::StateError;
use crate::reference::{lammps_from_particles, particles_from_lammps};
use crate::run::{CHECKPOINT_KIND, CHECKPOINT_VERSION};

/// Why a state could not be converted.
#[derive(Debug, thiserror::Error)]
pub enum ConvertError {
    /// The input's extension is not one this reads.
    #[error("{path}: unknown input type .{ext}: expected .data or a granum .bin checkpoint")]
    UnknownInput {
        /// The input.
        path: PathBuf,
        /// Its extension.
        ext: String,
    },
    /// The output's extension is not one this writes.
    #[error("{path}: unknown output type .{ext}: expected .data or .vtu")]
    UnknownOutput {
        /// The output.
        path: PathBuf,
        /// Its extension.
        ext: String,
    },
    /// A LAMMPS data file could not be read or written.
    #[error(transparent)]
    Lammps(#[from] LammpsError),
    /// A checkpoint could not be read.
    #[error(transparent)]
    Container(#[from] ContainerError),
    /// A checkpoint's header could not be decoded.
    #[error("{path}: {source}")]
    Decode {
        /// The checkpoint.
        path: PathBuf,
        /// Cause.
        source: DecodeError,
    },
    /// A checkpoint's state could not be decoded.
    #[error("decoding {path}: {source}")]
    State {
        /// The checkpoint.
        path: PathBuf,
        /// Cause.
        source: StateError,
    },
    /// The scenario stored in a checkpoint does not parse.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The `.vtu` file could not be written.
    #[error(transparent)]
    Vtu(#[from] granum_io::vtu::VtuError),
}

/// What [`convert`] wrote.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Converted {
    /// Particles written.
    pub particles: usize,
    /// Of which free.
    pub free: usize,
}

fn ext(p: &Path) -> String {
    p.extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase()
}

/// Reads a state: the particles, the box and a title.
pub fn read_state(path: &Path) -> Result<(Particles, [[f64; 2]; 3], String), ConvertError> {
    match ext(path).as_str() {
        "data" | "lmp" | "lammps" => {
            let d = LammpsData::read(path)?;
            Ok((particles_from_lammps(&d, 0.0), d.bounds, d.title.clone()))
        }
        "bin" => {
            let bytes = granum_io::container::read(path, CHECKPOINT_KIND, &[CHECKPOINT_VERSION])?;
            let mut dec = Decoder::new(&bytes);
            let scenario = dec
                .get_str()
                .map_err(|source| ConvertError::Decode {
                    path: path.to_path_buf(),
                    source,
                })?
                .to_string();
            let st = crate::checkpoint::decode_cell_state(&mut dec).map_err(|source| {
                ConvertError::State {
                    path: path.to_path_buf(),
                    source,
                }
            })?;
            let p = st.sim.particles;
            // box: the scenario's periodic length in y, the particles' extent elsewhere
            let scn = Scenario::from_toml_str(&scenario, "checkpoint")?;
            let mut b = [[f64::INFINITY, f64::NEG_INFINITY]; 3];
            for x in &p.pos {
                for k in 0..3 {
                    b[k][0] = b[k][0].min(x[k] - 1.0);
                    b[k][1] = b[k][1].max(x[k] + 1.0);
                }
            }
            b[1] = [0.0, scn.geometry.length];
            Ok((p, b, format!("granum state from {}", path.display())))
        }
        e => Err(ConvertError::UnknownInput {
            path: path.to_path_buf(),
            ext: e.to_string(),
        }),
    }
}

/// Converts the state in `input` into `output` (formats by extension).
pub fn convert(input: &Path, output: &Path) -> Result<Converted, ConvertError> {
    let (p, bounds, title) = read_state(input)?;
    match ext(output).as_str() {
        "data" | "lmp" | "lammps" => {
            lammps_from_particles(&p, bounds, &title).write(output)?;
        }
        "vtu" => {
            let a3 = |v: &[granum_dem::DVec3]| v.iter().map(|x| x.to_array()).collect::<Vec<_>>();
            let (pos, vel, omega, force) = (a3(&p.pos), a3(&p.vel), a3(&p.omega), a3(&p.force));
            let id: Vec<u64> = p.id.iter().map(|&i| i as u64).collect();
            let kind: Vec<u8> = p.kind.iter().map(|&k| k as u8).collect();
            granum_io::vtu::ParticleFrame {
                time: 0.0,
                position: &pos,
                radius: &p.radius,
                id: &id,
                kind: &kind,
                velocity: &vel,
                angular_velocity: &omega,
                force: &force,
            }
            .snapshot()
            .write(output)?;
        }
        e => {
            return Err(ConvertError::UnknownOutput {
                path: output.to_path_buf(),
                ext: e.to_string(),
            })
        }
    }
    Ok(Converted {
        particles: p.len(),
        free: p.n_free(),
    })
}
