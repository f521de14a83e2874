#pragma once
/// @file collective.h
/// @brief Agreeing on errors before any blocking exchange, so that a failing rank makes the
/// whole job fail with one message instead of leaving the others waiting in a collective.
#include <string>
#include <utility>
#include <vector>

#include <mpi.h>

#include <tetcast/core/error.h>

namespace tetcast::mpi {

/// An error every rank of a job agreed on; `what()` names the first failing rank.
class JobError : public Error {
  public:
    using Error::Error;
};

/// Collective: returns once every rank has called it, sleeping meanwhile (naps of 0.05 ms
/// growing to 1 ms). A blocking MPI call spins while it waits for a slower rank: on a node whose
/// cores the job shares (ranks, threads, other jobs) the spinning rank takes cycles from the one
/// it waits for.
void waitForAll(MPI_Comm comm);

/// Collective: each rank gives its error ("" for none). If any rank has one, every rank
/// throws JobError with the message of the lowest such rank ("rank R: message" when the job
/// has several ranks); else all return. Waits with waitForAll first: the ranks arrive here
/// from work of different lengths (a render).
void agree(MPI_Comm comm, const std::string& error);

/// Collective: every rank's `mine`, by rank, on rank 0 (empty elsewhere).
std::vector<std::string> gatherToRoot(MPI_Comm comm, const std::string& mine);

/// Collective: runs f() on every rank, then agree()s on what any of them threw.
template <class F>
void together(MPI_Comm comm, F&& f) {
    std::string error;
    try {
        std::forward<F>(f)();
    } catch (const std::exception& e) {
        error = e.what();
        if (error.empty()) error = "unknown error";
    }
    agree(comm, error);
}

}  // namespace tetcast::mpi
