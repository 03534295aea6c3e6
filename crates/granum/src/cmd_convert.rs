//! `granum convert IN OUT`: LAMMPS data files <-> granum states and ParaView.
//!
//! Inputs: a LAMMPS data file (`.data`, `.lmp`) or a granum checkpoint
//! (`checkpoint.bin`, `stage_*.bin`). Outputs by extension: `.data` (LAMMPS,
//! atom style sphere, type 1 free, type 2 fixed, with velocities) or `.vtu`.

use anyhow::{bail, Context, Result};
use granum_dem::Particles;
use granum_io::container::Decoder;
use granum_io::lammps::LammpsData;
use granum_study::reference::{lammps_from_particles, particles_from_lammps};
use granum_study::run::{CHECKPOINT_KIND, CHECKPOINT_VERSION};
use std::path::Path;

fn ext(p: &Path) -> String {
    p.extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase()
}

fn read_input(path: &Path) -> Result<(Particles, [[f64; 2]; 3], String)> {
    match ext(path).as_str() {
        "data" | "lmp" | "lammps" => {
            let d =
                LammpsData::read(path).with_context(|| format!("reading {}", path.display()))?;
            Ok((particles_from_lammps(&d, 0.0), d.bounds, d.title.clone()))
        }
        "bin" => {
            let bytes = granum_io::container::read(path, CHECKPOINT_KIND, &[CHECKPOINT_VERSION])?;
            let mut dec = Decoder::new(&bytes);
            let scenario = dec.get_str()?.to_string();
            let st = granum_study::checkpoint::decode_cell_state(&mut dec)
                .with_context(|| format!("decoding {}", path.display()))?;
            let p = st.sim.particles;
            // box: the scenario's periodic length in y, the particles' extent elsewhere
            let scn = granum_io::scenario::Scenario::from_toml_str(&scenario, "checkpoint")
                .map_err(|e| anyhow::anyhow!("{e}"))?;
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
        e => bail!(
            "{}: unknown input type .{e}: expected .data or a granum .bin checkpoint",
            path.display()
        ),
    }
}

pub fn convert(input: &Path, output: &Path) -> Result<()> {
    let (p, bounds, title) = read_input(input)?;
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
        e => bail!(
            "{}: unknown output type .{e}: expected .data or .vtu",
            output.display()
        ),
    }
    eprintln!(
        "wrote {} particles ({} free) to {}",
        p.len(),
        p.n_free(),
        output.display()
    );
    Ok(())
}
