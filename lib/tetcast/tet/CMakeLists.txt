target_sources(tetcast_core PRIVATE
    cell_splitter.cpp
    field_selector.cpp
    generators.cpp
    folds.cpp
    mesh_ops.cpp
    mesh_reorder.cpp
    mesh_stats.cpp
    partition.cpp
    tet_mesh.cpp
    face_matching.cpp
    tet_adjacency.cpp
    topology.cpp
    validation.cpp)
