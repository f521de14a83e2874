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

}  // namespace tetcast::test
