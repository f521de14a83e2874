#pragma once
/// @file walk_vdfi.h
/// @brief Internal: the VDFI of a face at one instruction-set level (tet_walk_vdfi.cpp), the one
/// function every method computes its face records with (View::computeVdfi calls the running
/// level's). Declared for the walk kernel units, after detail/isa_begin.h.
#if !defined(TETCAST_ISA_REGION)
#error "walk_vdfi.h: a kernel unit's header, included after detail/isa_begin.h"
#endif

namespace tetcast::walk {
namespace TETCAST_ISA_NS {

/// The VDFI of face `face` from its ascending corners `tri`, into `out`: the same bits on every
/// level (View::computeVdfi).
void computeVdfi(const View& V, Index face, const Triangle& tri, FaceVdfi& out);

}  // namespace TETCAST_ISA_NS
}  // namespace tetcast::walk
