target_sources(tetcast_core PRIVATE
    generators.cpp
    tet_mesh.cpp
    topology.cpp)
