#pragma once
/// @file surface_shapes.h
/// @brief Closed procedural triangle surfaces (cube, icosphere, torus) for tests and demos.
///
/// Every surface is closed, manifold and wound counter-clockwise seen from outside, so its
/// enclosed volume is positive.
/// @code
///   tetcast::SurfaceMesh s = tetcast::makeIcosphere({0, 0, 0}, 1.0, 2);  // 320 triangles
/// @endcode
#include <tetcast/tet/surface_mesh.h>

namespace tetcast {

/// The box [lo, hi] as 8 points and 12 triangles.
/// @throws ValueError if the box is empty or flat on some axis.
SurfaceMesh makeCubeSurface(const Vec3d& lo, const Vec3d& hi);

/// An icosahedron subdivided `subdivisions` times (20 * 4^s triangles), projected onto the
/// sphere. @throws ValueError if radius <= 0 or subdivisions is outside [0, 8].
SurfaceMesh makeIcosphere(const Vec3d& center, double radius, int subdivisions);

/// A torus around the z axis: tube centre radius `majorRadius`, tube radius `minorRadius`,
/// `majorSegments` x `minorSegments` quads split into triangles.
/// @throws ValueError unless 0 < minorRadius < majorRadius and both segment counts are in
/// [3, 4096].
SurfaceMesh makeTorus(double majorRadius, double minorRadius, int majorSegments, int minorSegments);

}  // namespace tetcast
