#include <tetcast/core/memory.h>

#include <cstdio>
#include <cstring>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace tetcast {

namespace {
std::uint64_t statusField(const char* key) {
    std::FILE* f = std::fopen("/proc/self/status", "r");
    if (!f) return 0;
    char line[256];
    std::uint64_t kb = 0;
    const std::size_t n = std::strlen(key);
    while (std::fgets(line, sizeof line, f)) {
        if (std::strncmp(line, key, n) == 0) {
            std::sscanf(line + n, "%lu", &kb);
            break;
        }
    }
    std::fclose(f);
    return kb * 1024;
}
}  // namespace

std::uint64_t peakRssBytes() {
    return statusField("VmHWM:");
}
std::uint64_t currentRssBytes() {
    return statusField("VmRSS:");
}
void releaseFreedMemory() {
#if defined(__GLIBC__)
    malloc_trim(0);
#endif
}
void reuseFreedMemory() {
#if defined(__GLIBC__)
    mallopt(M_MMAP_MAX, 0);
    mallopt(M_TRIM_THRESHOLD, 1 << 30);
#endif
}

}  // namespace tetcast
