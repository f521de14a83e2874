# Mesh files: .vtu (VTK XML), legacy .vtk, TetGen .node/.ele.
target_sources(tetcast_core PRIVATE
    array_convert.cpp
    base64.cpp
    file_bytes.cpp
    mesh_io.cpp
    pvtu_io.cpp
    tetgen_files_io.cpp
    vtk_legacy_io.cpp
    vtk_cells.cpp
    vtk_types.cpp
    vtu_io.cpp
    zlib_block.cpp)
# libdeflate inflates VTK's zlib blocks about twice as fast as zlib; zlib where it is missing.
if(TETCAST_HAVE_LIBDEFLATE)
    target_link_libraries(tetcast_core PRIVATE PkgConfig::DEFLATE)
    set_source_files_properties(zlib_block.cpp TARGET_DIRECTORY tetcast_core
        PROPERTIES COMPILE_DEFINITIONS TETCAST_HAVE_LIBDEFLATE)
endif()
