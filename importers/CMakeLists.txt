# Adapters that read third-party formats into tetcast types; each is its own target so the
# heavy headers (OpenVDB, OpenMesh) stay in few translation units.
# surface.cmake always defines the OpenMesh-free surface_core; the reader only with OpenMesh.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/surface.cmake)
    include(surface.cmake)
endif()
if(TETCAST_WITH_OPENVDB AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/vdb.cmake)
    include(vdb.cmake)
endif()
