target_sources(tetcast_render PRIVATE
    camera.cpp
    exr_attributes.cpp
    exr_header_check.cpp
    exr_io.cpp
    fragment.cpp
    integrator.cpp
    isa.cpp
    kernels.cpp
    prepare_mesh.cpp
    preintegration_table.cpp segment_weights.cpp
    render_options.cpp
    renderer.cpp
    scene.cpp
    scene_limits.cpp
    strict_json.cpp
    exact_side.cpp
    tet_walk_common.cpp
    transfer_function.cpp)

# The kernels, once per instruction-set level (detail/isa_begin.h): each an object library
# whose objects go into tetcast_render. TETCAST_NATIVE=ON: once, for the build machine.
set(_tetcast_kernel_sources tet_walk.cpp tet_walk_vdfi.cpp integrator_kernels.cpp)
if(TETCAST_NATIVE)
    set(_tetcast_isa_levels native)
else()
    set(_tetcast_isa_levels sse4 avx2 avx512)
endif()
set(_tetcast_isa_index_sse4 0)
set(_tetcast_isa_index_avx2 1)
set(_tetcast_isa_index_avx512 2)
set(_tetcast_isa_index_native 3)
foreach(level IN LISTS _tetcast_isa_levels)
    set(lib tetcast_render_${level})
    add_library(${lib} OBJECT ${_tetcast_kernel_sources})
    target_compile_definitions(${lib} PRIVATE
        TETCAST_ISA_LEVEL=${_tetcast_isa_index_${level}} TETCAST_ISA_NS=isa_${level})
    target_link_libraries(${lib} PRIVATE tetcast_core Imath::Imath Boost::headers
                                         $<BUILD_INTERFACE:tetcast_flags>)
    if(level STREQUAL "sse4")
        # SIMDe's 256-bit types in registers of 128 (internal, inlined functions only).
        target_compile_options(${lib} PRIVATE $<$<CXX_COMPILER_ID:GNU>:-Wno-psabi>)
    endif()
    target_sources(tetcast_render PRIVATE $<TARGET_OBJECTS:${lib}>)
endforeach()
