# Warnings and code-generation flags shared by every tetcast target.
add_library(tetcast_flags INTERFACE)
target_compile_options(tetcast_flags INTERFACE
    $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wpedantic -Wshadow=local -Wno-unused-parameter>
    # The traversal relies on every edge test being evaluated the same way wherever it is
    # inlined, so that all methods give bit-identical images: no FMA contraction.
    $<$<CXX_COMPILER_ID:GNU,Clang>:-ffp-contract=off>)
if(TETCAST_NATIVE)
    target_compile_options(tetcast_flags INTERFACE $<$<CXX_COMPILER_ID:GNU,Clang>:-march=native>)
endif()
