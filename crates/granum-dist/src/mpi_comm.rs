//! The transport over MPI (rsmpi on the system's MPI library): the
//! all-to-all of byte messages is one `MPI_Alltoall` of the sizes and one
//! `MPI_Alltoallv` of the bytes.

use crate::comm::{Comm, CommError};
use mpi::datatype::{Partition, PartitionMut};
use mpi::environment::Universe;
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;
use mpi::Count;

/// This process's rank in `MPI_COMM_WORLD`. MPI is finalized when it is
/// dropped (once per process).
pub struct MpiComm {
    world: SimpleCommunicator,
    // dropped last: finalizes MPI
    _universe: Universe,
}

impl MpiComm {
    /// Initializes MPI; `None` when it was initialized before in this
    /// process.
    pub fn init() -> Option<MpiComm> {
        let universe = mpi::initialize()?;
        let world = universe.world();
        Some(MpiComm {
            world,
            _universe: universe,
        })
    }
}

fn offsets(counts: &[Count]) -> Vec<Count> {
    counts
        .iter()
        .scan(0, |at, &c| {
            let here = *at;
            *at += c;
            Some(here)
        })
        .collect()
}

impl Comm for MpiComm {
    fn rank(&self) -> usize {
        self.world.rank() as usize
    }
    fn size(&self) -> usize {
        self.world.size() as usize
    }
    fn abort(&self, code: i32) {
        self.world.abort(code)
    }
    fn all_to_all(&self, out: Vec<Vec<u8>>) -> Result<Vec<Vec<u8>>, CommError> {
        let n = self.size();
        assert_eq!(out.len(), n, "one message per rank");
        let too_big = |len: usize| CommError {
            rank: self.rank(),
            message: format!("a message of {len} bytes exceeds MPI's count range"),
        };
        let send_counts: Vec<Count> = out
            .iter()
            .map(|m| Count::try_from(m.len()).map_err(|_| too_big(m.len())))
            .collect::<Result<_, _>>()?;
        let mut recv_counts: Vec<Count> = vec![0; n];
        self.world
            .all_to_all_into(&send_counts[..], &mut recv_counts[..]);
        let send: Vec<u8> = out.concat();
        let total: usize = recv_counts.iter().map(|&c| c as usize).sum();
        let mut recv = vec![0u8; total];
        let (sd, rd) = (offsets(&send_counts), offsets(&recv_counts));
        {
            let part = Partition::new(&send[..], &send_counts[..], &sd[..]);
            let mut part_mut = PartitionMut::new(&mut recv[..], &recv_counts[..], &rd[..]);
            self.world.all_to_all_varcount_into(&part, &mut part_mut);
        }
        Ok(recv_counts
            .iter()
            .zip(&rd)
            .map(|(&c, &at)| recv[at as usize..(at + c) as usize].to_vec())
            .collect())
    }
}
