#pragma once
/// @file atomic_file.h
/// @brief Write a file completely or not at all: a temp file beside it, then rename.
#include <cstdio>
#include <functional>
#include <string>

namespace tetcast {

/// Calls `write(tmpPath)` with a temporary path in the same directory as `path`, then renames
/// it to `path`. If `write` throws or the rename fails, the temporary file is removed and the
/// exception propagates; `path` is never left half written.
/// @throws IoError if the rename fails; whatever `write` throws.
void writeFileAtomically(const std::string& path,
                         const std::function<void(const std::string&)>& write);

/// Writes `bytes` to `path` atomically.
/// @throws IoError naming the file on any failure.
void writeBytesAtomically(const std::string& path, const std::string& bytes);

/// @throws IoError naming the file unless `path` is a regular file (a directory, FIFO or
/// device opens as a stream but has no size to check counts against).
void checkRegularInputFile(const std::string& path);

/// Reads a whole file into memory. @throws IoError naming the file.
std::string readFileBytes(const std::string& path);

}  // namespace tetcast
