#pragma once
/// @file file_bytes.h
/// @brief Internal: a file's bytes, memory-mapped (private, writable: parsers may work in
/// place) so a reader converts its arrays straight from the page cache, without a copy.
#include <cstddef>
#include <string>
#include <string_view>

namespace tetcast::detail {

class FileBytes {
  public:
    FileBytes() = default;
    /// Bytes already in memory.
    explicit FileBytes(std::string bytes) : mOwned(std::move(bytes)) {}
    /// The file mapped, or read where it cannot be mapped (a pipe, an empty file).
    /// @throws IoError as readFileBytes.
    static FileBytes open(const std::string& path);
    FileBytes(FileBytes&& o) noexcept;
    FileBytes& operator=(FileBytes&& o) noexcept;
    FileBytes(const FileBytes&) = delete;
    FileBytes& operator=(const FileBytes&) = delete;
    ~FileBytes();

    char* data() { return mMap ? mMap : mOwned.data(); }
    const char* data() const { return mMap ? mMap : mOwned.data(); }
    std::size_t size() const { return mMap ? mMapSize : mOwned.size(); }
    std::string_view view() const { return {data(), size()}; }
    char operator[](std::size_t i) const { return data()[i]; }
    std::size_t find(std::string_view s, std::size_t pos = 0) const { return view().find(s, pos); }
    std::size_t find(char c, std::size_t pos = 0) const { return view().find(c, pos); }
    std::size_t rfind(std::string_view s) const { return view().rfind(s); }

  private:
    void release();
    std::string mOwned;
    char* mMap = nullptr;
    std::size_t mMapSize = 0;
};

}  // namespace tetcast::detail
