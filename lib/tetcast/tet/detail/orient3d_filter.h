#pragma once
/// @file orient3d_filter.h
/// @brief Internal: the floating-point filter of orient3dSign (tet_mesh.h) on its own, for callers that
/// decide the uncertain cases their own way.
#include <tetcast/core/vec3.h>

namespace tetcast {

/// The sign of (b-a).((c-a)x(d-a)) where the floating-point filter is sure of it; 0 where it
/// is not (the sign may be anything) or the determinant is not finite.
int orient3dFiltered(const Vec3d& a, const Vec3d& b, const Vec3d& c, const Vec3d& d);

}  // namespace tetcast
