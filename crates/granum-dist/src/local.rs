//! Ranks as threads of one process, over channels: the decomposition's
//! tests run without MPI, and a user can try a rank count on one machine.

use crate::comm::{Comm, CommError};
use std::sync::mpsc::{channel, Receiver, Sender};

/// One in-process rank: a channel to and from every rank (messages between
/// two ranks arrive in the order sent, so the collectives pair up).
pub struct LocalComm {
    rank: usize,
    to: Vec<Sender<Vec<u8>>>,
    from: Vec<Receiver<Vec<u8>>>,
}

impl LocalComm {
    /// The `n` ranks of a new group.
    pub fn group(n: usize) -> Vec<LocalComm> {
        // chan[s][d]: from s to d
        let mut senders: Vec<Vec<Sender<Vec<u8>>>> = (0..n).map(|_| Vec::new()).collect();
        let mut receivers: Vec<Vec<Option<Receiver<Vec<u8>>>>> =
            (0..n).map(|_| (0..n).map(|_| None).collect()).collect();
        for (s, out) in senders.iter_mut().enumerate() {
            for row in receivers.iter_mut() {
                let (tx, rx) = channel();
                out.push(tx);
                row[s] = Some(rx);
            }
        }
        senders
            .into_iter()
            .zip(receivers)
            .enumerate()
            .map(|(rank, (to, from))| LocalComm {
                rank,
                to,
                from: from
                    .into_iter()
                    .map(|r| r.expect("every channel made"))
                    .collect(),
            })
            .collect()
    }

    /// Runs `f` on `n` ranks, one thread each; returns each rank's result,
    /// by rank. A rank that panics makes its peers' next collective fail.
    pub fn run<T: Send>(n: usize, f: impl Fn(LocalComm) -> T + Sync) -> Vec<T> {
        let f = &f;
        std::thread::scope(|s| {
            let handles: Vec<_> = Self::group(n)
                .into_iter()
                .map(|c| s.spawn(move || f(c)))
                .collect();
            handles
                .into_iter()
                .map(|h| h.join().unwrap_or_else(|e| std::panic::resume_unwind(e)))
                .collect()
        })
    }
}

impl Comm for LocalComm {
    fn rank(&self) -> usize {
        self.rank
    }
    fn size(&self) -> usize {
        self.to.len()
    }
    fn all_to_all(&self, out: Vec<Vec<u8>>) -> Result<Vec<Vec<u8>>, CommError> {
        assert_eq!(out.len(), self.size(), "one message per rank");
        let gone = |what: &str, r: usize| CommError {
            rank: self.rank,
            message: format!("rank {r} is gone ({what})"),
        };
        for (d, m) in out.into_iter().enumerate() {
            self.to[d].send(m).map_err(|_| gone("send", d))?;
        }
        (0..self.size())
            .map(|s| self.from[s].recv().map_err(|_| gone("receive", s)))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sized_exchange_refuses_a_message_of_another_length() {
        // each rank sends 3 bytes to rank 0 and 4 to rank 1; rank 1
        // expects 5 of itself
        let expect = [[3, 3], [4, 5]];
        let got = LocalComm::run(2, |c| {
            let r = c.rank() as u8;
            c.all_to_all_sized(vec![vec![r; 3], vec![r; 4]], &expect[c.rank()])
                .map(|m| m.iter().map(Vec::len).collect::<Vec<_>>())
                .map_err(|e| e.to_string())
        });
        assert_eq!(got[0], Ok(vec![3, 3]));
        assert_eq!(
            got[1],
            Err("rank 1: rank 1 sent 4 bytes where 5 were expected".to_string())
        );
        let g = LocalComm::run(3, |c| c.all_gather_sized(&[c.rank() as u8; 2]).unwrap());
        assert!(g
            .iter()
            .all(|m| *m == vec![vec![0, 0], vec![1, 1], vec![2, 2]]));
    }
}
