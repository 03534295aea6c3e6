//! The ranks `granum run` steps its cell on: under an MPI launcher
//! (`mpirun -n N`, `srun -n N`) with more than one process, the MPI ranks
//! (cargo feature `mpi`); else this process alone.

use anyhow::{bail, Result};
use granum_run::engine::Ranks;

/// The number of processes the launcher started, from its environment
/// (Open MPI, MPICH/PMI, SLURM), if any.
fn launched_processes() -> Option<usize> {
    ["OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "SLURM_STEP_NUM_TASKS"]
        .iter()
        .find_map(|v| std::env::var(v).ok()?.trim().parse().ok())
}

/// The ranks of this run.
pub fn detect() -> Result<Ranks> {
    let n = launched_processes().unwrap_or(1);
    if n <= 1 {
        return Ok(Ranks::One);
    }
    many(n)
}

#[cfg(feature = "mpi")]
fn many(n: usize) -> Result<Ranks> {
    let Some(c) = granum_dist::MpiComm::init() else {
        bail!("MPI was initialized twice in this process");
    };
    use granum_dist::Comm;
    if c.size() != n {
        bail!(
            "the launcher started {n} processes but MPI sees {} (is this granum built against the MPI of the launcher?)",
            c.size()
        );
    }
    Ok(Ranks::Many(std::rc::Rc::new(c)))
}

#[cfg(not(feature = "mpi"))]
fn many(n: usize) -> Result<Ranks> {
    bail!(
        "started as one of {n} processes of an MPI launcher, but this granum was built without MPI: \
         each process would run the whole cell into the same directory. Build it with \
         `cargo build --release -p granum --features mpi` (scripts/install-mpi.sh installs Open MPI), \
         or start one process"
    )
}
