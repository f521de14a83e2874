#pragma once
/// @file tet_mesh.h
/// @brief TetMesh: vertices, tetrahedra and named fields (scalars, vectors, tensors), as flat
/// arrays.
///
/// Positions are double, so a grid of 1e-2 cells at 1e6 from the origin keeps every vertex
/// distinct (the float ulp there is 0.0625). Element ids are 32-bit (`Index`); counts and
/// array offsets are 64-bit. A tet is positively oriented when
/// (p1-p0).((p2-p0)x(p3-p0)) > 0; `validateMesh` makes every tet so.
#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include <tetcast/core/bounds3.h>
#include <tetcast/core/vec3.h>

namespace tetcast {

/// Id of a vertex, tet or face. 32 bits: 2^31-1 elements, enough for 85M faces.
using Index = std::int32_t;
inline constexpr Index kNoIndex = -1;
inline constexpr std::int64_t kMaxElements = std::numeric_limits<Index>::max();
/// Most components a field may have (VTK arrays rarely exceed a 3x3 tensor).
inline constexpr int kMaxFieldComponents = 64;

using Tet = std::array<Index, 4>;
using Triangle = std::array<Index, 3>;

/// Local corner indices of the face opposite corner k, ordered so that for a positively
/// oriented tet the normal (b-a)x(c-a) points out of the tet.
inline constexpr int kTetFaceCorners[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};

enum class FieldAssociation { Point, Cell };

/// A named field: one value per vertex (linear in each tet) or per tet (constant), or, for a
/// vector or tensor, `components` values per vertex or tet, interleaved (x0 y0 z0 x1 ...), as
/// VTK stores them. The renderer takes a scalar: a component or the magnitude of a vector
/// (field_selector.h), computed when a render asks for it, so the readers keep the arrays as
/// they are and every other consumer of one-component fields is unchanged.
struct ScalarField {
    std::string name;
    FieldAssociation association = FieldAssociation::Point;
    std::vector<double> values;
    int components = 1;

    /// Values per vertex or tet: values.size() / components.
    std::size_t tuples() const {
        return components > 0 ? values.size() / std::size_t(components) : 0;
    }
};

/// An unstructured tetrahedral grid.
class TetMesh {
  public:
    std::vector<Vec3d> points;
    std::vector<Tet> tets;
    std::vector<ScalarField> fields;

    std::size_t numPoints() const { return points.size(); }
    std::size_t numTets() const { return tets.size(); }

    /// The field called `name`, or nullptr.
    const ScalarField* findField(std::string_view name) const;
    ScalarField* findField(std::string_view name);
    /// Adds (or replaces) a field of `components` values per vertex or tet.
    /// @throws ValueError if the value count does not match or components is not in 1..64.
    ScalarField& addField(std::string name, FieldAssociation association,
                          std::vector<double> values, int components = 1);
    /// Names of all fields, in order.
    std::vector<std::string> fieldNames() const;

    Bounds3d bounds() const;
    /// Bytes held by the arrays (capacity, not size).
    std::size_t memoryBytes() const;
};

/// Six times the signed volume of the tet (a,b,c,d), in double.
inline double orient3dFast(const Vec3d& a, const Vec3d& b, const Vec3d& c, const Vec3d& d) {
    return dot(b - a, cross(c - a, d - a));
}

/// Exact sign (-1, 0, +1) of (b-a).((c-a)x(d-a)): a floating-point filter, then exact
/// rational arithmetic when the filter cannot decide.
int orient3dSign(const Vec3d& a, const Vec3d& b, const Vec3d& c, const Vec3d& d);

}  // namespace tetcast
