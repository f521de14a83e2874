target_sources(tetcast_core PRIVATE
    generators.cpp
    mesh_stats.cpp
    tet_mesh.cpp
    tet_adjacency.cpp
    topology.cpp
    validation.cpp)
