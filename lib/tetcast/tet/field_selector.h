#pragma once
/// @file field_selector.h
/// @brief The scalar a scene's "field" names: a one-component field, a vector's magnitude or
/// one component of a vector or tensor.
///
/// @code
///   ScalarField storage;
///   const ScalarField& f = tetcast::selectScalarField(mesh, "velocity:x", storage);
/// @endcode
/// Selectors: "name" (the field itself, or the magnitude of a vector/tensor: the Euclidean
/// norm of its components, Frobenius for a tensor), "name:magnitude", "name:x|y|z" (components
/// 0, 1, 2) and "name:K" (component K, 0-based). A field whose whole name matches, colon
/// included, is taken as it is.
#include <string>
#include <string_view>

#include <tetcast/tet/tet_mesh.h>

namespace tetcast {

/// The scalar field `selector` names: the mesh's own field when it has one component and no
/// component is asked for (no copy), else `storage`, filled with the magnitude or component.
/// @throws ValueError naming the selector and listing the fields (with their components).
const ScalarField& selectScalarField(const TetMesh& mesh, std::string_view selector,
                                     ScalarField& storage);

/// "density, velocity (3 components)": the fields as an error message lists them.
std::string describeFields(const TetMesh& mesh);

}  // namespace tetcast
