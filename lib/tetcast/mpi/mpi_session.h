#pragma once
/// @file mpi_session.h
/// @brief MPI's lifetime for a tool, and whether a launcher started this process.
#include <mpi.h>

namespace tetcast::mpi {

/// Whether an MPI launcher started this process (mpirun / mpiexec of Open MPI, MPICH's
/// Hydra, or srun with PMI or PMIx): its environment names a rank. Needs no MPI call, so a
/// plain `tetcast render` never initialises MPI.
bool launchedByMpi();

/// Initialises MPI (threads: funneled, only the main thread calls MPI) unless it already is,
/// and finalises it on destruction if it initialised it. World communicator.
class Session {
  public:
    Session();
    ~Session();
    Session(const Session&) = delete;
    Session& operator=(const Session&) = delete;
    MPI_Comm comm() const { return MPI_COMM_WORLD; }
    int rank() const { return mRank; }
    int size() const { return mSize; }
    /// Ranks on this node (Open MPI's OMPI_COMM_WORLD_LOCAL_SIZE, SLURM's tasks per node;
    /// 1 if unknown): a rank's default thread count is the node's cores over it.
    int localSize() const;

  private:
    bool mOwned = false;
    int mRank = 0, mSize = 1;
};

}  // namespace tetcast::mpi
