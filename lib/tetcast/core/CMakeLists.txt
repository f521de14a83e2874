target_sources(tetcast_core PRIVATE
    atomic_file.cpp
    memory.cpp
    parallel.cpp)
