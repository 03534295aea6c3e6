//! The transport: what a rank needs from its peers. One collective, the
//! all-to-all of byte messages, carries everything the decomposition sends;
//! the in-process ranks ([`crate::local`]) and MPI (`mpi_comm`,
//! feature `mpi`) implement it.

/// A failure of the transport itself (a peer that is gone).
#[derive(Debug, thiserror::Error)]
#[error("rank {rank}: {message}")]
pub struct CommError {
    /// The rank that saw the failure.
    pub rank: usize,
    /// What failed.
    pub message: String,
}

/// One rank's view of the group of ranks running one cell.
pub trait Comm {
    /// This rank, 0..size.
    fn rank(&self) -> usize;
    /// Number of ranks.
    fn size(&self) -> usize;
    /// Sends `out[r]` to rank r (every rank, this one included) and returns
    /// what each rank sent to this one, by source rank. Collective: every
    /// rank calls it, the same number of times.
    fn all_to_all(&self, out: Vec<Vec<u8>>) -> Result<Vec<Vec<u8>>, CommError>;

    /// Stops every rank of the group now, after a failure that would leave
    /// the others waiting in a collective (MPI: `MPI_Abort`; in-process
    /// ranks see the failed rank's channels close instead, so nothing
    /// needs doing).
    fn abort(&self, _code: i32) {}

    /// Sends the same bytes to every rank; returns every rank's, by rank.
    fn all_gather(&self, mine: &[u8]) -> Result<Vec<Vec<u8>>, CommError> {
        self.all_to_all(vec![mine.to_vec(); self.size()])
    }
}
