# tetcast::mpi -- distributed rendering over MPI (built only when CMake finds MPI).
add_library(tetcast_mpi STATIC
    collective.cpp
    distributed_render.cpp
    image_space_render.cpp
    mesh_broadcast.cpp
    mpi_session.cpp
    shared_window.cpp
    tile_dealer.cpp)
add_library(tetcast::mpi ALIAS tetcast_mpi)
set_target_properties(tetcast_mpi PROPERTIES EXPORT_NAME mpi OUTPUT_NAME tetcast_mpi)
target_link_libraries(tetcast_mpi
    PUBLIC tetcast_render tetcast_core MPI::MPI_CXX nlohmann_json::nlohmann_json
    PRIVATE $<BUILD_INTERFACE:tetcast_flags>)

# Installed in its own export set, loaded by tetcastConfig.cmake only where the consumer finds
# MPI too: find_package(tetcast COMPONENTS mpi), or tetcast::mpi if TARGET tetcast::mpi.
include(GNUInstallDirs)
install(TARGETS tetcast_mpi EXPORT tetcastMpiTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(EXPORT tetcastMpiTargets NAMESPACE tetcast::
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/tetcast)
