//! The transport over MPI (rsmpi on the system's MPI library): the
//! all-to-all of byte messages is one `MPI_Alltoall` of the sizes and one
//! `MPI_Alltoallv` of the bytes, the latter alone where the sizes are known.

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

    /// The MPI counts of messages `out`.
    fn counts(&self, out: &[Vec<u8>]) -> Result<Vec<Count>, CommError> {
        assert_eq!(out.len(), self.size(), "one message per rank");
        self.counts_of(out.iter().map(Vec::len))
    }

    /// Lengths as MPI counts, an error where one exceeds their range.
    fn counts_of(&self, lens: impl Iterator<Item = usize>) -> Result<Vec<Count>, CommError> {
        lens.map(|len| {
            Count::try_from(len).map_err(|_| CommError {
                rank: self.rank(),
                message: format!("a message of {len} bytes exceeds MPI's count range"),
            })
        })
        .collect()
    }

    /// `MPI_Alltoallv` of `out` with the given counts; the messages
    /// received, by source rank.
    fn varcount(
        &self,
        out: &[Vec<u8>],
        send_counts: &[Count],
        recv_counts: &[Count],
    ) -> Result<Vec<Vec<u8>>, CommError> {
        let send: Vec<u8> = out.concat();
        let total: usize = recv_counts.iter().map(|&c| c as usize).sum();
        let mut recv = vec![0u8; total];
        let total_err = || CommError {
            rank: self.rank(),
            message: "the messages of one exchange exceed MPI's count range (2 GiB)".into(),
        };
        let sd = offsets(send_counts).ok_or_else(total_err)?;
        let rd = offsets(recv_counts).ok_or_else(total_err)?;
        {
            let part = Partition::new(&send[..], send_counts, &sd[..]);
            let mut part_mut = PartitionMut::new(&mut recv[..], recv_counts, &rd[..]);
            self.world.all_to_all_varcount_into(&part, &mut part_mut);
        }
        Ok(recv_counts
            .iter()
            .zip(&rd)
            .map(|(&c, &at)| recv[at as usize..(at + c) as usize].to_vec())
            .collect())
    }
}

/// Each block's offset, None where the total exceeds MPI's count range.
fn offsets(counts: &[Count]) -> Option<Vec<Count>> {
    let mut at: Count = 0;
    let mut out = Vec::with_capacity(counts.len());
    for &c in counts {
        out.push(at);
        at = at.checked_add(c)?;
    }
    Some(out)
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
        let send_counts = self.counts(&out)?;
        let mut recv_counts: Vec<Count> = vec![0; self.size()];
        self.world
            .all_to_all_into(&send_counts[..], &mut recv_counts[..]);
        self.varcount(&out, &send_counts, &recv_counts)
    }

    /// `MPI_Alltoallv` alone: the lengths are known.
    fn all_to_all_sized(
        &self,
        out: Vec<Vec<u8>>,
        lens: &[usize],
    ) -> Result<Vec<Vec<u8>>, CommError> {
        let send_counts = self.counts(&out)?;
        let recv_counts = self.counts_of(lens.iter().copied())?;
        self.varcount(&out, &send_counts, &recv_counts)
    }

    /// `MPI_Allgather` of the bytes alone: every rank sends as many.
    fn all_gather_sized(&self, mine: &[u8]) -> Result<Vec<Vec<u8>>, CommError> {
        let n = self.size();
        if mine.is_empty() {
            self.world.barrier();
            return Ok(vec![Vec::new(); n]);
        }
        let mut recv = vec![0u8; n * mine.len()];
        self.world.all_gather_into(mine, &mut recv[..]);
        Ok(recv.chunks_exact(mine.len()).map(<[u8]>::to_vec).collect())
    }

    /// `MPI_Allgather` of the sizes, `MPI_Allgatherv` of the bytes: each
    /// rank's message crosses once, not once per destination as through
    /// [`Comm::all_to_all`].
    fn all_gather(&self, mine: &[u8]) -> Result<Vec<Vec<u8>>, CommError> {
        let n = self.size();
        let count = self.counts_of(std::iter::once(mine.len()))?[0];
        let mut counts: Vec<Count> = vec![0; n];
        self.world.all_gather_into(&count, &mut counts[..]);
        let at = offsets(&counts).ok_or_else(|| CommError {
            rank: self.rank(),
            message: "the messages of one gather exceed MPI's count range (2 GiB)".into(),
        })?;
        let total: usize = counts.iter().map(|&c| c as usize).sum();
        let mut recv = vec![0u8; total];
        {
            let mut part = PartitionMut::new(&mut recv[..], &counts[..], &at[..]);
            self.world.all_gather_varcount_into(mine, &mut part);
        }
        Ok(counts
            .iter()
            .zip(&at)
            .map(|(&c, &a)| recv[a as usize..(a + c) as usize].to_vec())
            .collect())
    }
}
