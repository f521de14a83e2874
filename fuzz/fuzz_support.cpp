/// @file fuzz_support.cpp
/// @brief The per-process temp input file and the invariant report of fuzz_target.h.
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <mutex>

#include "fuzz_target.h"

namespace tetcast::fuzz {
namespace {

std::string tempDir() {
    if (const char* e = std::getenv("TETCAST_FUZZ_TMP"); e && *e) return e;
    std::error_code ec;
    // A memory file system keeps a million writes off the disk.
    if (std::filesystem::is_directory("/dev/shm", ec) && access("/dev/shm", W_OK) == 0)
        return "/dev/shm";
    return std::filesystem::temp_directory_path(ec).string();
}

std::map<std::string, std::string>& files() {
    // Never destroyed: removeFiles runs at exit, after the statics made later are gone.
    static auto* f = new std::map<std::string, std::string>;
    return *f;
}

void removeFiles() {
    for (const auto& [ext, path] : files()) std::remove(path.c_str());
}

}  // namespace

const std::string& inputFile(const std::uint8_t* data, std::size_t size,
                             const std::string& extension) {
    static const bool registered = (std::atexit(removeFiles), true);
    (void)registered;
    auto it = files().find(extension);
    if (it == files().end()) {
        const std::string path =
            tempDir() + "/tetcast-fuzz-" + std::to_string(getpid()) + "-input" + extension;
        it = files().emplace(extension, path).first;
    }
    std::FILE* fp = std::fopen(it->second.c_str(), "wb");
    if (!fp || (size && std::fwrite(data, 1, size, fp) != size) || std::fclose(fp) != 0) {
        std::fprintf(stderr, "fuzz: cannot write the input file %s\n", it->second.c_str());
        std::abort();
    }
    return it->second;
}

void invariantBroken(const std::string& what) {
    std::fprintf(stderr, "==fuzz== ERROR: %s\n", what.c_str());
    std::abort();
}

}  // namespace tetcast::fuzz
