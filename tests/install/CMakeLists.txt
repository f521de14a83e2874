# Installs this build tree into a scratch prefix, then configures, builds and runs the
# standalone consumer examples/find_package against it. Needs the whole tree built
# (cmake --install installs every target), as the test suite does.
add_test(NAME install_find_package
    COMMAND ${CMAKE_COMMAND}
        -DBUILD_DIR=${PROJECT_BINARY_DIR}
        -DEXAMPLE_DIR=${PROJECT_SOURCE_DIR}/examples/find_package
        -DCONSUMER_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
        -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/work
        -DGENERATOR=${CMAKE_GENERATOR}
        -DCXX=${CMAKE_CXX_COMPILER}
        -DBUILD_TYPE=${CMAKE_BUILD_TYPE}
        -DSANITIZE=${TETCAST_SANITIZE}
        -P ${CMAKE_CURRENT_SOURCE_DIR}/install_consumer.cmake)
set_tests_properties(install_find_package PROPERTIES TIMEOUT 300 LABELS install)
# The header check of install_find_package catches each fault it looks for.
add_test(NAME install_header_check_self_test
    COMMAND ${CMAKE_COMMAND} -DSELF_TEST_DIR=${CMAKE_CURRENT_BINARY_DIR}/header_check_self_test
        -P ${CMAKE_CURRENT_SOURCE_DIR}/check_installed_headers.cmake)
set_tests_properties(install_header_check_self_test PROPERTIES LABELS install)

# The optional component mpi, where tetcast was built with MPI: a consumer of tetcast::mpi
# run under mpirun -np 2 (as root and on shared memory only, as tests/mpi runs).
find_program(TETCAST_INSTALL_MPIRUN NAMES mpirun mpiexec HINTS ${MPIEXEC_EXECUTABLE})
if(TARGET tetcast_mpi AND TETCAST_INSTALL_MPIRUN)
    add_test(NAME install_find_package_mpi
        COMMAND ${CMAKE_COMMAND}
            -DBUILD_DIR=${PROJECT_BINARY_DIR}
            -DEXAMPLE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/mpi_consumer
            -DCONSUMER_DIR=
            -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/work_mpi
            -DGENERATOR=${CMAKE_GENERATOR}
            -DCXX=${CMAKE_CXX_COMPILER}
            -DBUILD_TYPE=${CMAKE_BUILD_TYPE}
            -DSANITIZE=${TETCAST_SANITIZE}
            -DEXAMPLE_EXE=mpi_consumer
            "-DEXPECT=2 ranks: mpi ok"
            "-DLAUNCHER=${TETCAST_INSTALL_MPIRUN} --oversubscribe -np 2"
            -P ${CMAKE_CURRENT_SOURCE_DIR}/install_consumer.cmake)
    set_tests_properties(install_find_package_mpi PROPERTIES TIMEOUT 300 LABELS "install;mpi"
        ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_btl=self,vader;OMPI_MCA_btl_vader_single_copy_mechanism=none")
    # Sanitizer builds: whole stacks for Open MPI's leaks at exit (tests/mpi/CMakeLists.txt).
    if(TETCAST_SANITIZE MATCHES "address")
        set_tests_properties(install_find_package_mpi PROPERTIES
            ENVIRONMENT_MODIFICATION "LSAN_OPTIONS=string_append::fast_unwind_on_malloc=0")
    endif()
endif()

# The installed static libraries carry AVX only inside the dispatched kernels (portable builds).
if(NOT TETCAST_NATIVE)
    find_program(TETCAST_OBJDUMP objdump)
    if(TETCAST_OBJDUMP)
        set(_tetcast_archives $<TARGET_FILE:tetcast_core> $<TARGET_FILE:tetcast_render>)
        foreach(t tetcast_surface_core tetcast_surface tetcast_vdb tetcast_tetgen)
            if(TARGET ${t})
                list(APPEND _tetcast_archives $<TARGET_FILE:${t}>)
            endif()
        endforeach()
        add_test(NAME archives_avx_only_in_kernels
            COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/avx_outside_kernels.sh ${_tetcast_archives})
        set_tests_properties(archives_avx_only_in_kernels PROPERTIES LABELS install)
    endif()
endif()
