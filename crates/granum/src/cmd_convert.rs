//! `granum convert IN OUT`: LAMMPS data files <-> granum states and ParaView
//! (see `granum_run::convert` for the formats).

use crate::args::ConvertArgs;
use anyhow::Result;

/// `granum convert IN OUT`.
pub fn convert(a: ConvertArgs) -> Result<()> {
    let c = granum_run::convert::convert(&a.input, &a.output)?;
    eprintln!(
        "wrote {} particles ({} free) to {}",
        c.particles,
        c.free,
        a.output.display()
    );
    Ok(())
}
