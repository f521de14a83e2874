# Warnings and code-generation flags shared by every tetcast target.
add_library(tetcast_flags INTERFACE)
target_compile_options(tetcast_flags INTERFACE
    $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wpedantic -Wshadow=local -Wno-unused-parameter>
    # The traversal relies on every edge test being evaluated the same way wherever it is
    # inlined, so that all methods give bit-identical images: no FMA contraction.
    $<$<CXX_COMPILER_ID:GNU,Clang>:-ffp-contract=off>)
# Portable by default: baseline x86-64-v2 (SSE4.2, POPCNT); the render kernels add their own
# levels and are chosen at run time (lib/tetcast/render/detail/isa_begin.h, render/isa.h).
# TETCAST_NATIVE=ON: everything for the build machine's CPU, the kernels once.
if(TETCAST_NATIVE)
    target_compile_options(tetcast_flags INTERFACE $<$<CXX_COMPILER_ID:GNU,Clang>:-march=native>)
    target_compile_definitions(tetcast_flags INTERFACE TETCAST_ISA_NATIVE)
else()
    target_compile_options(tetcast_flags INTERFACE $<$<CXX_COMPILER_ID:GNU,Clang>:-march=x86-64-v2>)
endif()
