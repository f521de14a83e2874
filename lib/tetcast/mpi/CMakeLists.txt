# tetcast::mpi -- distributed rendering over MPI (built only when CMake finds MPI).
add_library(tetcast_mpi STATIC
    collective.cpp
    distributed_render.cpp
    mpi_session.cpp)
add_library(tetcast::mpi ALIAS tetcast_mpi)
set_target_properties(tetcast_mpi PROPERTIES EXPORT_NAME mpi OUTPUT_NAME tetcast_mpi)
target_link_libraries(tetcast_mpi
    PUBLIC tetcast_render tetcast_core MPI::MPI_CXX nlohmann_json::nlohmann_json
    PRIVATE $<BUILD_INTERFACE:tetcast_flags>)
