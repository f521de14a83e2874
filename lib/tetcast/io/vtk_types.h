#pragma once
/// @file vtk_types.h
/// @brief VTK's scalar and cell types, shared by the .vtu and legacy .vtk readers and writers.
///
/// The readers keep arrays as raw bytes of their file type and convert them in one pass into
/// the TetMesh arrays (`visitScalars`), so there is no per-element allocation and no
/// intermediate copy for the common types.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>

namespace tetcast {

/// The numeric types of VTK data arrays.
enum class ScalarType {
    Int8,
    UInt8,
    Int16,
    UInt16,
    Int32,
    UInt32,
    Int64,
    UInt64,
    Float32,
    Float64
};

/// Bytes per value.
std::size_t scalarTypeSize(ScalarType type);
/// True for Float32 and Float64.
inline bool isFloatType(ScalarType type) {
    return type == ScalarType::Float32 || type == ScalarType::Float64;
}
/// The XML name ("Int32", "Float64", ...).
const char* vtuTypeName(ScalarType type);
/// Parses an XML type name; nullopt if unknown.
std::optional<ScalarType> scalarTypeFromVtuName(std::string_view name);
/// Parses a legacy type name ("float", "unsigned_char", "vtktypeint64", "vtkIdType", ...).
std::optional<ScalarType> scalarTypeFromLegacyName(std::string_view name);

/// VTK_TETRA, the one cell type a TetMesh holds.
inline constexpr int kVtkTetra = 10;
/// "VTK_HEXAHEDRON" for 12 and so on; "unknown cell type" for types VTK does not define.
const char* vtkCellTypeName(std::int64_t type);

/// True on a big-endian host.
inline bool hostIsBigEndian() {
    const std::uint16_t one = 1;
    unsigned char b;
    std::memcpy(&b, &one, 1);
    return b == 0;
}

namespace detail {
template <typename T>
inline T loadScalar(const char* p, bool swap) {
    T v;
    if (!swap) {
        std::memcpy(&v, p, sizeof(T));
        return v;
    }
    char b[sizeof(T)];
    for (std::size_t k = 0; k < sizeof(T); ++k) b[k] = p[sizeof(T) - 1 - k];
    std::memcpy(&v, b, sizeof(T));
    return v;
}
template <typename T, typename F>
inline void visitTyped(const char* src, bool swap, std::size_t count, F&& f) {
    if (swap) {
        for (std::size_t i = 0; i < count; ++i) f(i, loadScalar<T>(src + i * sizeof(T), true));
    } else {
        for (std::size_t i = 0; i < count; ++i) f(i, loadScalar<T>(src + i * sizeof(T), false));
    }
}
}  // namespace detail

/// Calls f(i, value) for the `count` values of `type` at `src` (byte-swapped if `swap`),
/// `value` having the file's C++ type. The type switch is outside the loop.
template <typename F>
void visitScalars(const char* src, ScalarType type, bool swap, std::size_t count, F&& f) {
    switch (type) {
        case ScalarType::Int8:
            return detail::visitTyped<std::int8_t>(src, swap, count, f);
        case ScalarType::UInt8:
            return detail::visitTyped<std::uint8_t>(src, swap, count, f);
        case ScalarType::Int16:
            return detail::visitTyped<std::int16_t>(src, swap, count, f);
        case ScalarType::UInt16:
            return detail::visitTyped<std::uint16_t>(src, swap, count, f);
        case ScalarType::Int32:
            return detail::visitTyped<std::int32_t>(src, swap, count, f);
        case ScalarType::UInt32:
            return detail::visitTyped<std::uint32_t>(src, swap, count, f);
        case ScalarType::Int64:
            return detail::visitTyped<std::int64_t>(src, swap, count, f);
        case ScalarType::UInt64:
            return detail::visitTyped<std::uint64_t>(src, swap, count, f);
        case ScalarType::Float32:
            return detail::visitTyped<float>(src, swap, count, f);
        case ScalarType::Float64:
            return detail::visitTyped<double>(src, swap, count, f);
    }
}

/// Converts `count` values to double into `dst` (a bulk copy when the file holds native
/// Float64).
void convertToDouble(const char* src, ScalarType type, bool swap, std::size_t count, double* dst);

/// x - prev as text for messages ("?" where the difference does not fit 64 bits).
inline std::string differenceText(std::int64_t x, std::int64_t prev) {
    std::int64_t d = 0;
    return __builtin_sub_overflow(x, prev, &d) ? std::string("?") : std::to_string(d);
}

/// Converts `count` values to 64-bit integers clamped to [INT64_MIN, INT64_MAX]; for vertex
/// ids and offsets. A float value is truncated (callers reject float id arrays first).
inline std::int64_t toInt64(std::uint64_t v) {
    return v > std::uint64_t(INT64_MAX) ? INT64_MAX : std::int64_t(v);
}
template <typename T>
inline std::int64_t toInt64(T v) {
    if constexpr (std::is_floating_point_v<T>) {
        return v >= 9.2e18 ? INT64_MAX : (v <= -9.2e18 ? INT64_MIN : std::int64_t(v != v ? -1 : v));
    } else {
        return std::int64_t(v);
    }
}

/// Appends `values` as raw bytes of `type` in host order (for writers); integer types truncate.
void appendConverted(const double* values, std::size_t count, ScalarType type, std::string& out);

}  // namespace tetcast
