#pragma once
/// @file
/// @brief ReaderMessages: a file reader's errors and notes, each one line that names the file.

#include <string>
#include <utility>

#include <tetcast/core/error.h>
#include <tetcast/io/mesh_read_report.h>

namespace tetcast::detail {

/// Base of the readers that parse a whole file: error() throws IoError("NAME: ..."), note()
/// records "NAME: ..." in the caller's report (if it asked for one).
class ReaderMessages {
  protected:
    ReaderMessages(std::string name, MeshReadReport* report)
        : mName(std::move(name)), mReport(report) {}

    template <typename... Args>
    [[noreturn]] void error(Args&&... args) const {
        fail<IoError>(mName, ": ", std::forward<Args>(args)...);
    }

    template <typename... Args>
    void note(Args&&... args) const {
        if (mReport) mReport->notes.push_back(concat(mName, ": ", args...));
    }

    std::string mName;
    MeshReadReport* mReport = nullptr;
};

}  // namespace tetcast::detail
