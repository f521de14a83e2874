target_sources(tetcast_render PRIVATE
    camera.cpp
    exr_io.cpp
    integrator.cpp
    preintegration_table.cpp segment_weights.cpp
    renderer.cpp
    scene.cpp
    scene_limits.cpp
    strict_json.cpp
    exact_side.cpp
    tet_walk.cpp
    transfer_function.cpp)
