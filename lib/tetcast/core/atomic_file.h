#pragma once
/// @file atomic_file.h
/// @brief Write a file completely or not at all: a temp file beside it, then rename.
#include <cstdio>
#include <functional>
#include <string>

namespace tetcast {

/// @throws IoError if `path` exists and is not a regular file: a symbolic link, FIFO, device
/// or directory is never replaced by a regular file (writeFileAtomically checks this first;
/// tools call it before long work).
void checkReplaceableOutput(const std::string& path);

/// Calls `write(tmpPath)` with a temporary path in the same directory as `path`, then renames
/// it to `path`. If `write` throws or the rename fails, the temporary file is removed and the
/// exception propagates; `path` is never left half written.
/// @throws IoError if the rename fails; whatever `write` throws.
void writeFileAtomically(const std::string& path,
                         const std::function<void(const std::string&)>& write);

/// Removes the temporary files a killed writeFileAtomically(path) left beside `path`
/// (`PATH.tmp.PID.*` whose process no longer runs). Returns how many it removed.
int removeStaleTempFiles(const std::string& path);

/// Writes `bytes` to `path` atomically.
/// @throws IoError naming the file on any failure.
void writeBytesAtomically(const std::string& path, const std::string& bytes);

/// @throws IoError naming the file unless `path` is a regular file (a directory, FIFO or
/// device opens as a stream but has no size to check counts against).
void checkRegularInputFile(const std::string& path);

/// Reads a whole file into memory. @throws IoError naming the file.
std::string readFileBytes(const std::string& path);

}  // namespace tetcast
