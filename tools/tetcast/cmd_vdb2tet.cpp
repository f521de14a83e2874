// tetcast vdb2tet (being written)
#include <CLI/CLI.hpp>

#include <tetcast/core/error.h>

#include "commands.h"

namespace tetcast::cli {

void addVdb2TetCommand(CLI::App& app) {
    auto* cmd = app.add_subcommand("vdb2tet", "(not yet available)");
    cmd->callback([] { fail<Error>("vdb2tet: not yet available"); });
}

}  // namespace tetcast::cli

namespace tetcast::cli {
void addExampleVdbCommand(CLI::App& app) {
    auto* cmd = app.add_subcommand("example-vdb", "(not yet available)");
    cmd->callback([] { fail<Error>("example-vdb: not yet available"); });
}
}  // namespace tetcast::cli
