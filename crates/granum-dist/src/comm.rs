//! The transport: what a rank needs from its peers. One collective, the
//! all-to-all of byte messages, carries everything the decomposition sends
//! (its sized forms skip the exchange of lengths where they are known);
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

    /// [`Self::all_to_all`] where this rank knows the length of each
    /// message it receives (`lens[r]` bytes from rank r): over MPI one
    /// collective instead of two (the lengths need no exchange). A message
    /// of another length is a bug of the caller: an error here; over MPI a
    /// longer one aborts (a truncated receive) and a shorter one is not
    /// seen, so a caller whose lengths could disagree puts a count in the
    /// message and checks it.
    fn all_to_all_sized(
        &self,
        out: Vec<Vec<u8>>,
        lens: &[usize],
    ) -> Result<Vec<Vec<u8>>, CommError> {
        let back = self.all_to_all(out)?;
        check_lens(self.rank(), &back, lens)?;
        Ok(back)
    }

    /// [`Self::all_gather`] where every rank sends `mine.len()` bytes.
    fn all_gather_sized(&self, mine: &[u8]) -> Result<Vec<Vec<u8>>, CommError> {
        let back = self.all_gather(mine)?;
        check_lens(self.rank(), &back, &vec![mine.len(); self.size()])?;
        Ok(back)
    }
}

/// An error unless message r is `lens[r]` bytes long, for every r.
pub(crate) fn check_lens(rank: usize, got: &[Vec<u8>], lens: &[usize]) -> Result<(), CommError> {
    match got.iter().zip(lens).position(|(m, &n)| m.len() != n) {
        None if got.len() == lens.len() => Ok(()),
        None => Err(CommError {
            rank,
            message: format!("{} messages where {} were expected", got.len(), lens.len()),
        }),
        Some(r) => Err(CommError {
            rank,
            message: format!(
                "rank {r} sent {} bytes where {} were expected",
                got[r].len(),
                lens[r]
            ),
        }),
    }
}
