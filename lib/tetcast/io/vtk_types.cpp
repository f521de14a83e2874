#include <tetcast/io/vtk_types.h>

namespace tetcast {

std::size_t scalarTypeSize(ScalarType type) {
    switch (type) {
        case ScalarType::Int8:
        case ScalarType::UInt8:
            return 1;
        case ScalarType::Int16:
        case ScalarType::UInt16:
            return 2;
        case ScalarType::Int32:
        case ScalarType::UInt32:
        case ScalarType::Float32:
            return 4;
        case ScalarType::Int64:
        case ScalarType::UInt64:
        case ScalarType::Float64:
            return 8;
    }
    return 1;
}

const char* vtuTypeName(ScalarType type) {
    switch (type) {
        case ScalarType::Int8:
            return "Int8";
        case ScalarType::UInt8:
            return "UInt8";
        case ScalarType::Int16:
            return "Int16";
        case ScalarType::UInt16:
            return "UInt16";
        case ScalarType::Int32:
            return "Int32";
        case ScalarType::UInt32:
            return "UInt32";
        case ScalarType::Int64:
            return "Int64";
        case ScalarType::UInt64:
            return "UInt64";
        case ScalarType::Float32:
            return "Float32";
        case ScalarType::Float64:
            return "Float64";
    }
    return "?";
}

std::optional<ScalarType> scalarTypeFromVtuName(std::string_view name) {
    static const std::pair<std::string_view, ScalarType> kNames[] = {
        {"Int8", ScalarType::Int8},       {"UInt8", ScalarType::UInt8},
        {"Int16", ScalarType::Int16},     {"UInt16", ScalarType::UInt16},
        {"Int32", ScalarType::Int32},     {"UInt32", ScalarType::UInt32},
        {"Int64", ScalarType::Int64},     {"UInt64", ScalarType::UInt64},
        {"Float32", ScalarType::Float32}, {"Float64", ScalarType::Float64}};
    for (const auto& [n, t] : kNames)
        if (n == name) return t;
    return std::nullopt;
}

std::optional<ScalarType> scalarTypeFromLegacyName(std::string_view name) {
    // "long" is 64-bit as VTK writes it on LP64 systems; vtkIdType is 64-bit in VTK 9.
    static const std::pair<std::string_view, ScalarType> kNames[] = {
        {"char", ScalarType::Int8},
        {"signed_char", ScalarType::Int8},
        {"unsigned_char", ScalarType::UInt8},
        {"short", ScalarType::Int16},
        {"unsigned_short", ScalarType::UInt16},
        {"int", ScalarType::Int32},
        {"unsigned_int", ScalarType::UInt32},
        {"long", ScalarType::Int64},
        {"unsigned_long", ScalarType::UInt64},
        {"long_long", ScalarType::Int64},
        {"unsigned_long_long", ScalarType::UInt64},
        {"vtkIdType", ScalarType::Int64},
        {"vtktypeint8", ScalarType::Int8},
        {"vtktypeuint8", ScalarType::UInt8},
        {"vtktypeint16", ScalarType::Int16},
        {"vtktypeuint16", ScalarType::UInt16},
        {"vtktypeint32", ScalarType::Int32},
        {"vtktypeuint32", ScalarType::UInt32},
        {"vtktypeint64", ScalarType::Int64},
        {"vtktypeuint64", ScalarType::UInt64},
        {"float", ScalarType::Float32},
        {"double", ScalarType::Float64}};
    for (const auto& [n, t] : kNames)
        if (n == name) return t;
    return std::nullopt;
}

const char* vtkCellTypeName(std::int64_t type) {
    switch (type) {
        case 0:
            return "VTK_EMPTY_CELL";
        case 1:
            return "VTK_VERTEX";
        case 2:
            return "VTK_POLY_VERTEX";
        case 3:
            return "VTK_LINE";
        case 4:
            return "VTK_POLY_LINE";
        case 5:
            return "VTK_TRIANGLE";
        case 6:
            return "VTK_TRIANGLE_STRIP";
        case 7:
            return "VTK_POLYGON";
        case 8:
            return "VTK_PIXEL";
        case 9:
            return "VTK_QUAD";
        case 10:
            return "VTK_TETRA";
        case 11:
            return "VTK_VOXEL";
        case 12:
            return "VTK_HEXAHEDRON";
        case 13:
            return "VTK_WEDGE";
        case 14:
            return "VTK_PYRAMID";
        case 15:
            return "VTK_PENTAGONAL_PRISM";
        case 16:
            return "VTK_HEXAGONAL_PRISM";
        case 21:
            return "VTK_QUADRATIC_EDGE";
        case 22:
            return "VTK_QUADRATIC_TRIANGLE";
        case 23:
            return "VTK_QUADRATIC_QUAD";
        case 24:
            return "VTK_QUADRATIC_TETRA";
        case 25:
            return "VTK_QUADRATIC_HEXAHEDRON";
        case 26:
            return "VTK_QUADRATIC_WEDGE";
        case 27:
            return "VTK_QUADRATIC_PYRAMID";
        case 42:
            return "VTK_POLYHEDRON";
        case 71:
            return "VTK_LAGRANGE_TETRAHEDRON";
        case 72:
            return "VTK_LAGRANGE_HEXAHEDRON";
        default:
            return "unknown cell type";
    }
}

void convertToDouble(const char* src, ScalarType type, bool swap, std::size_t count, double* dst) {
    if (type == ScalarType::Float64 && !swap) {
        if (count > 0) std::memcpy(dst, src, count * sizeof(double));
        return;
    }
    visitScalars(src, type, swap, count, [dst](std::size_t i, auto v) { dst[i] = double(v); });
}

void appendConverted(const double* values, std::size_t count, ScalarType type, std::string& out) {
    const std::size_t start = out.size();
    const std::size_t size = scalarTypeSize(type);
    out.resize(start + count * size);
    char* o = out.data() + start;
    auto put = [&](auto tag) {
        using T = decltype(tag);
        for (std::size_t i = 0; i < count; ++i) {
            const T v = T(values[i]);
            std::memcpy(o + i * sizeof(T), &v, sizeof(T));
        }
    };
    switch (type) {
        case ScalarType::Int8:
            put(std::int8_t{});
            break;
        case ScalarType::UInt8:
            put(std::uint8_t{});
            break;
        case ScalarType::Int16:
            put(std::int16_t{});
            break;
        case ScalarType::UInt16:
            put(std::uint16_t{});
            break;
        case ScalarType::Int32:
            put(std::int32_t{});
            break;
        case ScalarType::UInt32:
            put(std::uint32_t{});
            break;
        case ScalarType::Int64:
            put(std::int64_t{});
            break;
        case ScalarType::UInt64:
            put(std::uint64_t{});
            break;
        case ScalarType::Float32:
            put(float{});
            break;
        case ScalarType::Float64:
            if (count > 0) std::memcpy(o, values, count * sizeof(double));
            break;
    }
}

}  // namespace tetcast
