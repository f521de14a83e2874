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

/// Collective: each rank gives its error ("" for none). If any rank has one, every rank
/// throws JobError with the message of the lowest such rank ("rank R: message" when the job
/// has several ranks); else all return.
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
