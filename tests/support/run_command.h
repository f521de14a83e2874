#pragma once
/// @file run_command.h
/// @brief Runs a shell command for the tool-level tests: its exit code and its output.
#include <string>

namespace tetcast::test {

struct RunResult {
    int exitCode = -1;  ///< -1 if the command could not start or did not exit normally
    std::string out;    ///< stdout and stderr together
};

/// Runs `command` through the shell with stderr merged into stdout.
RunResult runCommand(const std::string& command);

struct SplitRunResult {
    int exitCode = -1;  ///< -1 if the command could not start or did not exit normally
    std::string out, err;
};

/// Runs `command` through the shell with stdout and stderr captured apart, stdin closed: for
/// the tests that check what goes to which stream.
SplitRunResult runCommandSplit(const std::string& command);

#ifdef TETCAST_TOOL
/// Runs the tetcast tool (TETCAST_TOOL, which tetcast_add_gtest defines) with `args`, after
/// `prefix` when given (a limit, an emulator, a change of folder).
inline RunResult runTool(const std::string& args, const std::string& prefix = "") {
    return runCommand((prefix.empty() ? "" : prefix + " ") + "\"" + TETCAST_TOOL + "\" " + args);
}

/// runTool, stdout and stderr apart (runCommandSplit).
inline SplitRunResult runToolSplit(const std::string& args) {
    return runCommandSplit(std::string("\"") + TETCAST_TOOL + "\" " + args);
}
#endif

}  // namespace tetcast::test
