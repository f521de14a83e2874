// tetcast render (being written)
#include <CLI/CLI.hpp>

#include <tetcast/core/error.h>

#include "commands.h"

namespace tetcast::cli {

void addRenderCommand(CLI::App& app) {
    auto* cmd = app.add_subcommand("render", "(not yet available)");
    cmd->callback([] { fail<Error>("render: not yet available"); });
}

}  // namespace tetcast::cli
