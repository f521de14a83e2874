# Every third-party dependency is found here once, as imported targets.
# See README.md ("Dependencies") for what each one is for.
find_package(Threads REQUIRED)
find_package(TBB REQUIRED CONFIG)
find_package(ZLIB REQUIRED)
find_package(pugixml REQUIRED CONFIG)
find_package(nlohmann_json 3 REQUIRED CONFIG)
find_package(Imath 3 REQUIRED CONFIG)
find_package(OpenEXR 3 REQUIRED CONFIG)
find_package(PNG REQUIRED)
find_package(Boost 1.70 REQUIRED)   # header-only parts: multiprecision (exact predicates), math
find_package(PkgConfig REQUIRED)
pkg_check_modules(CERF REQUIRED IMPORTED_TARGET libcerf)
pkg_check_modules(DEFLATE QUIET IMPORTED_TARGET libdeflate)   # optional: faster .vtu inflate
if(DEFLATE_FOUND)
    set(TETCAST_HAVE_LIBDEFLATE ON)
else()
    set(TETCAST_HAVE_LIBDEFLATE OFF)
endif()
if(TETCAST_BUILD_TOOLS OR TETCAST_BUILD_BENCH)
    find_package(CLI11 2 REQUIRED CONFIG)
endif()
if(TETCAST_WITH_TETGEN)
    find_path(TETGEN_INCLUDE_DIR tetgen.h REQUIRED)
    find_library(TETGEN_LIBRARY tet REQUIRED)
    if(NOT TARGET TetGen::tet)
        add_library(TetGen::tet UNKNOWN IMPORTED)
        # Debian's libtet was built with -DTETLIBRARY; consumers must define it too.
        set_target_properties(TetGen::tet PROPERTIES
            IMPORTED_LOCATION "${TETGEN_LIBRARY}"
            INTERFACE_INCLUDE_DIRECTORIES "${TETGEN_INCLUDE_DIR}"
            INTERFACE_COMPILE_DEFINITIONS TETLIBRARY)
    endif()
endif()
if(TETCAST_WITH_OPENMESH)
    find_package(OpenMesh REQUIRED CONFIG)
endif()
if(TETCAST_WITH_OPENVDB)
    # Debian ships only a Find module for OpenVDB.
    list(APPEND CMAKE_MODULE_PATH /usr/lib/x86_64-linux-gnu/cmake/OpenVDB)
    find_package(OpenVDB REQUIRED)
endif()
