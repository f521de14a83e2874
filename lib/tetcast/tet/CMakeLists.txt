target_sources(tetcast_core PRIVATE
    generators.cpp
    mesh_stats.cpp
    tet_mesh.cpp
    topology.cpp
    validation.cpp)
