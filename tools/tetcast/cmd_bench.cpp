// tetcast bench (being written)
#include <CLI/CLI.hpp>

#include <tetcast/core/error.h>

#include "commands.h"

namespace tetcast::cli {

void addBenchCommand(CLI::App& app) {
    auto* cmd = app.add_subcommand("bench", "(not yet available)");
    cmd->callback([] { fail<Error>("bench: not yet available"); });
}

}  // namespace tetcast::cli
