// tetcast info (being written)
#include <CLI/CLI.hpp>

#include <tetcast/core/error.h>

#include "commands.h"

namespace tetcast::cli {

void addInfoCommand(CLI::App& app) {
    auto* cmd = app.add_subcommand("info", "(not yet available)");
    cmd->callback([] { fail<Error>("info: not yet available"); });
}

}  // namespace tetcast::cli
