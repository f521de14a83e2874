#include "support/run_command.h"

#include <sys/wait.h>

#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace tetcast::test {

RunResult runCommand(const std::string& command) {
    RunResult r;
    FILE* p = popen((command + " 2>&1").c_str(), "r");
    if (!p) return r;
    std::array<char, 4096> buf;
    std::size_t n;
    while ((n = std::fread(buf.data(), 1, buf.size(), p)) > 0) r.out.append(buf.data(), n);
    const int status = pclose(p);
    r.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return r;
}

namespace {

// A new empty file in the temp folder; its path.
std::string scratchFile() {
    std::string path = (std::filesystem::temp_directory_path() / "tetcast_run_XXXXXX").string();
    const int fd = mkstemp(path.data());
    if (fd >= 0) close(fd);
    return path;
}

std::string readAndRemove(const std::string& path) {
    std::stringstream ss;
    ss << std::ifstream(path).rdbuf();
    std::filesystem::remove(path);
    return ss.str();
}

}  // namespace

SplitRunResult runCommandSplit(const std::string& command) {
    const std::string out = scratchFile(), err = scratchFile();
    const int status =
        std::system((command + " >\"" + out + "\" 2>\"" + err + "\" </dev/null").c_str());
    SplitRunResult r;
    r.exitCode = status != -1 && WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.out = readAndRemove(out);
    r.err = readAndRemove(err);
    return r;
}

}  // namespace tetcast::test
