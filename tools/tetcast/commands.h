#pragma once
/// @file commands.h
/// @brief The subcommands of the `tetcast` program. Each registers itself on the app and
/// sets its callback; a callback throws on error and main() prints the one-line message.
namespace CLI {
class App;
}

namespace tetcast::cli {

void addInfoCommand(CLI::App& app);
void addRenderCommand(CLI::App& app);
void addBenchCommand(CLI::App& app);
void addPartitionCommand(CLI::App& app);
void addMesh2TetCommand(CLI::App& app);
void addVdb2TetCommand(CLI::App& app);
/// `tetcast example-vdb`: writes a procedural VDB (for the demo); lives in cmd_vdb2tet.cpp.
void addExampleVdbCommand(CLI::App& app);

/// Exit code of the running subcommand (set by callbacks that finish with a partial failure).
extern int gExitCode;

}  // namespace tetcast::cli
