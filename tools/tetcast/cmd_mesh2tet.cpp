// tetcast mesh2tet (being written)
#include <CLI/CLI.hpp>

#include <tetcast/core/error.h>

#include "commands.h"

namespace tetcast::cli {

void addMesh2TetCommand(CLI::App& app) {
    auto* cmd = app.add_subcommand("mesh2tet", "(not yet available)");
    cmd->callback([] { fail<Error>("mesh2tet: not yet available"); });
}

}  // namespace tetcast::cli
