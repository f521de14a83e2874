#pragma once
/// @file exact_side.h
/// @brief Internal: the exact sign of a ray's side against a mesh edge (the traversal's
/// fallback when the float side is within its rounding error of zero).
///
/// The ray of screen point (X, Y) is the exact line O + t (f + X r + Y u) (perspective) or
/// (O + X r + Y u) + t f (orthographic), with the View's double vectors and the float X, Y.
/// The edge's corners are taken as fl(A - O), fl(B - O), the same doubles View::computeVdfi
/// starts from. On that configuration the sign is computed without rounding, so the signs a
/// ray gets against all edges are those of a real line: every tet it enters has exactly one
/// exit. Ties (the ray meets the edge's line) follow the float path's rule: the sign of the
/// X coefficient, then of Y; an edge whose side function is identically zero uses the
/// shifted eye (tilted view) of computeVdfi.
#include <tetcast/core/vec3.h>

namespace tetcast::walk {

struct View;

/// +1 or -1: the exact, tie-broken sign of the side of the ray at (X, Y) against the canonical
/// edge (A, B) (A the corner with the smaller vertex id), in mesh coordinates.
int exactEdgeSign(const View& view, const Vec3d& A, const Vec3d& B, float X, float Y);

}  // namespace tetcast::walk
