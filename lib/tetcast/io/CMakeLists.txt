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
    vtu_io.cpp)
