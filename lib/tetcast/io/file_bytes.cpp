#include <tetcast/io/detail/file_bytes.h>

#include <utility>

#include <tetcast/core/atomic_file.h>

#ifdef __linux__
#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>
#endif

namespace tetcast::detail {

FileBytes FileBytes::open(const std::string& path) {
#ifdef __linux__
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd >= 0) {
        struct stat st {};
        void* p = MAP_FAILED;
        if (fstat(fd, &st) == 0 && S_ISREG(st.st_mode) && st.st_size > 0)
            // Not MAP_POPULATE: that faults the whole file in on this one thread before any
            // parsing (a tenth of a zlib read's CPU); faulted lazily, the pages come in on the
            // threads that convert them, in parallel.
            p = mmap(nullptr, std::size_t(st.st_size), PROT_READ | PROT_WRITE, MAP_PRIVATE, fd,
                     0);
        ::close(fd);
        if (p != MAP_FAILED) {
            FileBytes f;
            f.mMap = static_cast<char*>(p);
            f.mMapSize = std::size_t(st.st_size);
            return f;
        }
    }
#endif
    // Not mappable (or not openable): the plain read, with its messages.
    return FileBytes(readFileBytes(path));
}

FileBytes::FileBytes(FileBytes&& o) noexcept
    : mOwned(std::move(o.mOwned)),
      mMap(std::exchange(o.mMap, nullptr)),
      mMapSize(std::exchange(o.mMapSize, 0)) {}

FileBytes& FileBytes::operator=(FileBytes&& o) noexcept {
    if (this != &o) {
        release();
        mOwned = std::move(o.mOwned);
        mMap = std::exchange(o.mMap, nullptr);
        mMapSize = std::exchange(o.mMapSize, 0);
    }
    return *this;
}

FileBytes::~FileBytes() {
    release();
}

void FileBytes::release() {
#ifdef __linux__
    if (mMap) munmap(mMap, mMapSize);
#endif
    mMap = nullptr;
    mMapSize = 0;
}

}  // namespace tetcast::detail
