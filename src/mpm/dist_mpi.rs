//! The [`Comm`] of an MPI job (feature `mpi`): rsmpi's world communicator.
//!
//! Every call is a collective of `MPI_COMM_WORLD` made by the run's main thread (the thread team
//! never calls it), so MPI is initialised at its lowest threading level.

use super::dist::Comm;
use mpi::Count;
use mpi::collective::SystemOperation;
use mpi::datatype::{Partition, PartitionMut};
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;

/// The MPI world of this process (kept alive for the run: dropping it finalises MPI).
pub struct MpiComm {
    _universe: mpi::environment::Universe,
    world: SimpleCommunicator,
    rank: usize,
    size: usize,
}

impl std::fmt::Debug for MpiComm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "MpiComm(rank {} of {})", self.rank, self.size)
    }
}

// SAFETY: the communicator is used by one thread at a time (the run's main thread; see the
// module's documentation); MPI's handles are plain integers or pointers owned by the library
unsafe impl Send for MpiComm {}
unsafe impl Sync for MpiComm {}

/// Whether this process was started by an MPI launcher (OpenMPI's, MPICH's or a PMI one): a plain
/// `seaice run` then does not initialise MPI at all.
pub fn launched_by_mpirun() -> bool {
    [
        "OMPI_COMM_WORLD_SIZE",
        "PMI_SIZE",
        "PMIX_RANK",
        "MPI_LOCALNRANKS",
    ]
    .iter()
    .any(|v| std::env::var_os(v).is_some())
}

impl MpiComm {
    /// Initialises MPI (once per process); `None` if it was initialised already.
    pub fn init() -> Option<MpiComm> {
        let universe = mpi::initialize()?;
        let world = universe.world();
        let (rank, size) = (world.rank() as usize, world.size() as usize);
        Some(MpiComm {
            _universe: universe,
            world,
            rank,
            size,
        })
    }
}

/// Displacements of `counts` laid end to end.
fn displs(counts: &[Count]) -> Vec<Count> {
    counts
        .iter()
        .scan(0, |s, &c| {
            let d = *s;
            *s += c;
            Some(d)
        })
        .collect()
}

/// `flat` cut into pieces of `counts`.
fn split(flat: Vec<f64>, counts: &[Count]) -> Vec<Vec<f64>> {
    let mut at = 0;
    counts
        .iter()
        .map(|&c| {
            let v = flat[at..at + c as usize].to_vec();
            at += c as usize;
            v
        })
        .collect()
}

impl Comm for MpiComm {
    fn rank(&self) -> usize {
        self.rank
    }

    fn size(&self) -> usize {
        self.size
    }

    fn max_f64(&self, v: &mut [f64]) {
        let send = v.to_vec();
        self.world
            .all_reduce_into(&send[..], v, SystemOperation::max());
    }

    fn sum_u64(&self, v: &mut [u64]) {
        let send = v.to_vec();
        self.world
            .all_reduce_into(&send[..], v, SystemOperation::sum());
    }

    fn exchange(&self, send: &[Vec<f64>]) -> Vec<Vec<f64>> {
        assert_eq!(send.len(), self.size, "one buffer per rank");
        let counts: Vec<Count> = send.iter().map(|b| b.len() as Count).collect();
        let mut rcounts = vec![0 as Count; self.size];
        self.world.all_to_all_into(&counts[..], &mut rcounts[..]);
        let flat: Vec<f64> = send.concat();
        let total: usize = rcounts.iter().map(|&c| c as usize).sum();
        let mut rflat = vec![0.0; total];
        {
            let sp = Partition::new(&flat[..], &counts[..], displs(&counts));
            let rd = displs(&rcounts);
            let mut rp = PartitionMut::new(&mut rflat[..], &rcounts[..], rd);
            self.world.all_to_all_varcount_into(&sp, &mut rp);
        }
        split(rflat, &rcounts)
    }

    fn neighbours(&self, send: &[(usize, Vec<f64>)], recv: &[(usize, usize)]) -> Vec<Vec<f64>> {
        let mut out: Vec<Vec<f64>> = recv.iter().map(|&(_, n)| vec![0.0; n]).collect();
        mpi::request::scope(|scope| {
            let reqs: Vec<_> = send
                .iter()
                .map(|(d, buf)| {
                    self.world
                        .process_at_rank(*d as i32)
                        .immediate_send(scope, &buf[..])
                })
                .collect();
            for (&(s, _), v) in recv.iter().zip(out.iter_mut()) {
                self.world
                    .process_at_rank(s as i32)
                    .receive_into(&mut v[..]);
            }
            for r in reqs {
                r.wait();
            }
        });
        out
    }

    fn gather_f64(&self, v: &[f64]) -> Option<Vec<Vec<f64>>> {
        let root = self.world.process_at_rank(0);
        let n = v.len() as Count;
        if self.rank == 0 {
            let mut counts = vec![0 as Count; self.size];
            root.gather_into_root(&n, &mut counts[..]);
            let total: usize = counts.iter().map(|&c| c as usize).sum();
            let mut flat = vec![0.0; total];
            {
                let d = displs(&counts);
                let mut rp = PartitionMut::new(&mut flat[..], &counts[..], d);
                root.gather_varcount_into_root(v, &mut rp);
            }
            Some(split(flat, &counts))
        } else {
            root.gather_into(&n);
            root.gather_varcount_into(v);
            None
        }
    }
}
