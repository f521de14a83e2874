# MPI tests: the library's distributed render and the tool under mpirun, -np 1, 2 and 4
# (--oversubscribe: more ranks than this machine's cores). As root, Open MPI needs the two
# OMPI_ALLOW_RUN_AS_ROOT variables.
if(NOT TARGET tetcast_mpi)
    message(STATUS "tetcast: no MPI, no MPI tests")
    return()
endif()
find_program(TETCAST_MPIRUN NAMES mpirun mpiexec HINTS ${MPIEXEC_EXECUTABLE})
if(NOT TETCAST_MPIRUN)
    message(WARNING "tetcast: mpirun not found (Debian: openmpi-bin); no MPI tests")
    return()
endif()
set(_tetcast_mpi_env
    "OMPI_ALLOW_RUN_AS_ROOT=1" "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1"
    "OMPI_MCA_rmaps_base_oversubscribe=1"
    # No network interface probing on a CI box: ranks talk through shared memory.
    "OMPI_MCA_btl=self,vader" "OMPI_MCA_btl_vader_single_copy_mechanism=none")

# Sanitizer builds: Open MPI keeps allocations for the process's life (components it loads
# with dlopen and closes before exit, libmpi's operator tables, ORTE's and libevent's state;
# MPI_Finalize does not free them). Built without frame pointers, its frames end ASan's fast
# unwinder at one frame, often in a closed component no suppression can name: the ranks unwind
# malloc's stacks the slow way instead, so that scripts/sanitizers/lsan.supp matches the
# Open MPI libraries below them and tetcast's own leaks in the ranks are still reported.
# test_mpi_tool does the same for the mpirun it starts (mpi_tool_test.cpp).
set(_tetcast_mpi_env_modification "")
if(TETCAST_SANITIZE MATCHES "address")
    set(_tetcast_mpi_env_modification "LSAN_OPTIONS=string_append::fast_unwind_on_malloc=0")
endif()

add_executable(test_mpi mpi_render_test.cpp ../render/reference.cpp)
target_link_libraries(test_mpi PRIVATE tetcast_mpi tetcast_render tetcast_core GTest::gtest
                      Boost::headers tetcast_flags)
target_include_directories(test_mpi PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(test_mpi PRIVATE TETCAST_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp")
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/tmp)
foreach(np 1 2 4)
    add_test(NAME mpi_render_np${np}
             COMMAND ${TETCAST_MPIRUN} --oversubscribe -np ${np} $<TARGET_FILE:test_mpi>)
    set_tests_properties(mpi_render_np${np} PROPERTIES ENVIRONMENT "${_tetcast_mpi_env}"
                         ENVIRONMENT_MODIFICATION "${_tetcast_mpi_env_modification}"
                         TIMEOUT 300 LABELS mpi PROCESSORS 2)
endforeach()

if(TARGET tetcast_tool)
    tetcast_add_gtest(test_mpi_tool SOURCES mpi_tool_test.cpp
        LIBS tetcast_render tetcast_core nlohmann_json::nlohmann_json)
    target_compile_definitions(test_mpi_tool PRIVATE TETCAST_MPIRUN="${TETCAST_MPIRUN}")
endif()
