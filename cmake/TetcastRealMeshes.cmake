# tetcast_real_meshes(<dir-var> <name>...): extracts the named surfaces of CGAL's data set
# (Debian package libcgal-demo, installed by scripts/setup.sh) into the build tree once, and
# sets <dir-var> to the folder holding data/meshes/<name>, or to "" if the tarball is absent.
# For the tests (tests/support) and the benchmarks: nothing outside the repository is read.
set(TETCAST_CGAL_DATA "/usr/share/doc/libcgal-dev/data.tar.gz" CACHE FILEPATH
    "CGAL's data set (Debian package libcgal-demo): real surfaces for the tests and benchmarks")

function(tetcast_real_meshes dir_var)
    set(root ${PROJECT_BINARY_DIR}/test_data/cgal)
    if(NOT EXISTS ${TETCAST_CGAL_DATA})
        set(${dir_var} "" PARENT_SCOPE)
        return()
    endif()
    set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${TETCAST_CGAL_DATA})
    set(patterns "")
    foreach(name IN LISTS ARGN)
        if(NOT EXISTS ${root}/data/meshes/${name})
            list(APPEND patterns data/meshes/${name})
        endif()
    endforeach()
    if(patterns)
        file(ARCHIVE_EXTRACT INPUT ${TETCAST_CGAL_DATA} DESTINATION ${root} PATTERNS ${patterns})
    endif()
    set(${dir_var} ${root} PARENT_SCOPE)
endfunction()
