#pragma once
/// @file array_convert.h
/// @brief Internal: a file's arrays converted into the TetMesh's, in parallel chunks.
#include <atomic>
#include <cstddef>
#include <cstdint>

#include <tetcast/io/vtk_types.h>
#include <tetcast/tet/tet_mesh.h>

namespace tetcast::detail {

/// convertToDouble over `count` values, in parallel chunks.
void convertToDoubleParallel(const char* src, ScalarType type, bool swap, std::size_t count,
                             double* dst);

/// Vertex ids: `count` integers (any integer type) into `dst` as Index, on the calling thread.
/// Returns the first position whose value is outside [0, limit), or `count`.
std::size_t convertIds(const char* src, ScalarType type, bool swap, std::size_t count, Index* dst,
                       std::int64_t limit);

/// slot = min(slot, value), atomically.
void atomicMinSize(std::atomic<std::size_t>& slot, std::size_t value);

/// Vertex ids: `count` integers (any integer type) into `dst` as Index. Returns the first
/// position whose value is outside [0, limit), or `count` when all are in range (the values
/// out of range are written truncated).
std::size_t convertIdsParallel(const char* src, ScalarType type, bool swap, std::size_t count,
                               Index* dst, std::int64_t limit);

}  // namespace tetcast::detail
