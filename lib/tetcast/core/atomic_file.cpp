#include <tetcast/core/atomic_file.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <tetcast/core/error.h>

namespace tetcast {

namespace {
std::string tempPathFor(const std::string& path) {
    static thread_local std::mt19937_64 rng(std::random_device{}() ^ std::uint64_t(getpid()));
    std::ostringstream os;
    os << path << ".tmp." << getpid() << "." << std::hex << (rng() & 0xffffffffu);
    return os.str();
}
}  // namespace

void checkReplaceableOutput(const std::string& path) {
    struct stat st {};
    if (::lstat(path.c_str(), &st) != 0) return;  // nothing there (or unreadable: open says)
    if (S_ISLNK(st.st_mode))
        fail<IoError>(path, ": is a symbolic link; refusing to replace it (write to its target)");
    if (S_ISDIR(st.st_mode)) fail<IoError>(path, ": is a directory");
    if (!S_ISREG(st.st_mode))
        fail<IoError>(path, ": is not a regular file (a FIFO or device?); refusing to replace it");
}

void writeFileAtomically(const std::string& path,
                         const std::function<void(const std::string&)>& write) {
    checkReplaceableOutput(path);
    const std::string tmp = tempPathFor(path);
    try {
        write(tmp);
    } catch (...) {
        std::remove(tmp.c_str());
        throw;
    }
    if (std::rename(tmp.c_str(), path.c_str()) != 0) {
        const int err = errno;
        std::remove(tmp.c_str());
        fail<IoError>(path, ": cannot write: ", std::strerror(err));
    }
}

int removeStaleTempFiles(const std::string& path) {
    namespace fs = std::filesystem;
    const fs::path p(path);
    const fs::path dir = p.has_parent_path() ? p.parent_path() : fs::path(".");
    const std::string prefix = p.filename().string() + ".tmp.";
    std::error_code ec;
    int removed = 0;
    for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
        const std::string name = it->path().filename().string();
        if (name.rfind(prefix, 0) != 0) continue;
        // PATH.tmp.PID.HEX: leave the files of a process still running (it may be writing).
        char* stop = nullptr;
        const long pid = std::strtol(name.c_str() + prefix.size(), &stop, 10);
        if (pid <= 0 || *stop != '.') continue;
        if (::kill(pid_t(pid), 0) == 0 || errno != ESRCH) continue;
        std::error_code rm;
        if (fs::remove(it->path(), rm)) ++removed;
    }
    return removed;
}

void writeBytesAtomically(const std::string& path, const std::string& bytes) {
    writeFileAtomically(path, [&](const std::string& tmp) {
        std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
        if (!out) fail<IoError>(path, ": cannot open for writing: ", std::strerror(errno));
        out.write(bytes.data(), std::streamsize(bytes.size()));
        out.flush();
        if (!out) fail<IoError>(path, ": write failed (disk full?)");
    });
}

void checkRegularInputFile(const std::string& path) {
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0)
        fail<IoError>(path, ": cannot open: ", std::strerror(errno));
    if (S_ISDIR(st.st_mode)) fail<IoError>(path, ": is a directory, not a file");
    if (!S_ISREG(st.st_mode)) fail<IoError>(path, ": not a regular file (a FIFO or device?)");
}

std::string readFileBytes(const std::string& path) {
    checkRegularInputFile(path);
    std::ifstream in(path, std::ios::binary);
    if (!in) fail<IoError>(path, ": cannot open: ", std::strerror(errno));
    in.seekg(0, std::ios::end);
    const std::streamoff size = in.tellg();
    if (size < 0) fail<IoError>(path, ": cannot read (not a regular file?)");
    in.seekg(0, std::ios::beg);
    std::string bytes(std::size_t(size), '\0');
    in.read(bytes.data(), size);
    if (!in) fail<IoError>(path, ": read failed");
    return bytes;
}

}  // namespace tetcast
