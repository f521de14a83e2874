# cmake -DBUILD_DIR=.. -DEXAMPLE_DIR=.. -DCONSUMER_DIR=.. -DWORK_DIR=.. -DGENERATOR=.. -DCXX=..
#       -DBUILD_TYPE=.. -P install_consumer.cmake
# 1. cmake --install BUILD_DIR into WORK_DIR/prefix; 2. check that the installed headers are a
# closed set without instruction-set branches (check_installed_headers.cmake); 3. configure
# EXAMPLE_DIR against that prefix only (no package registry, no build tree), build it, run it;
# 4. the same for CONSUMER_DIR (every installed header, built with -mavx2 and without): both
# builds link and render the same bits (skipped with an empty CONSUMER_DIR).
foreach(var BUILD_DIR EXAMPLE_DIR CONSUMER_DIR WORK_DIR GENERATOR CXX)
    if(NOT DEFINED ${var})
        message(FATAL_ERROR "install_consumer.cmake: ${var} is not set")
    endif()
endforeach()
if(NOT BUILD_TYPE)
    set(BUILD_TYPE Release)
endif()
# Optional: the consumer's executable, what its output must contain, a launcher (mpirun ...).
if(NOT EXAMPLE_EXE)
    set(EXAMPLE_EXE find_package_example)
endif()
if(NOT EXPECT)
    set(EXPECT "counts ok")
endif()
separate_arguments(launcher UNIX_COMMAND "${LAUNCHER}")
set(prefix ${WORK_DIR}/prefix)
set(build ${WORK_DIR}/build)
file(REMOVE_RECURSE ${WORK_DIR})

function(run what)
    execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
    if(NOT rc EQUAL 0)
        message(FATAL_ERROR "${what} failed (${rc}):\n${out}\n${err}")
    endif()
    set(run_output "${out}" PARENT_SCOPE)
endfunction()

run("install" ${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${prefix})
file(GLOB_RECURSE config ${prefix}/*/tetcastConfig.cmake)
if(NOT config)
    message(FATAL_ERROR "no tetcastConfig.cmake under ${prefix}")
endif()
foreach(header tetcast/tet/topology.h tetcast/core/version.h)
    if(NOT EXISTS ${prefix}/include/${header})
        message(FATAL_ERROR "${header} was not installed under ${prefix}/include")
    endif()
endforeach()

set(INCLUDE_DIR ${prefix}/include)
include(${CMAKE_CURRENT_LIST_DIR}/check_installed_headers.cmake)

# A sanitizer build's archives need the sanitizer runtimes at the consumer's link.
set(link_flags "")
if(SANITIZE)
    set(link_flags "-fsanitize=${SANITIZE}")
endif()
run("configure" ${CMAKE_COMMAND} -S ${EXAMPLE_DIR} -B ${build} -G ${GENERATOR}
    -DCMAKE_BUILD_TYPE=${BUILD_TYPE} -DCMAKE_CXX_COMPILER=${CXX}
    "-DCMAKE_EXE_LINKER_FLAGS=${link_flags}"
    -DCMAKE_PREFIX_PATH=${prefix}
    -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF -DCMAKE_FIND_USE_SYSTEM_PACKAGE_REGISTRY=OFF)
# The package must come from the prefix, never from a build tree.
file(STRINGS ${build}/CMakeCache.txt dir_line REGEX "^tetcast_DIR:")
string(FIND "${dir_line}" "${prefix}" at)
if(at EQUAL -1)
    message(FATAL_ERROR "tetcast was found outside the install prefix: ${dir_line}")
endif()
run("build" ${CMAKE_COMMAND} --build ${build})
run("run" ${launcher} ${build}/${EXAMPLE_EXE})
message(STATUS "${run_output}")
if(NOT run_output MATCHES "${EXPECT}")
    message(FATAL_ERROR "unexpected output of the consumer:\n${run_output}")
endif()

if(NOT CONSUMER_DIR)  # -DCONSUMER_DIR= : the example only
    return()
endif()
set(consumer ${WORK_DIR}/consumer)
run("configure the consumer" ${CMAKE_COMMAND} -S ${CONSUMER_DIR} -B ${consumer} -G ${GENERATOR}
    -DCMAKE_BUILD_TYPE=${BUILD_TYPE} -DCMAKE_CXX_COMPILER=${CXX}
    "-DCMAKE_EXE_LINKER_FLAGS=${link_flags}"
    -DCMAKE_PREFIX_PATH=${prefix} -DTETCAST_INCLUDE_DIR=${prefix}/include
    -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF -DCMAKE_FIND_USE_SYSTEM_PACKAGE_REGISTRY=OFF)
run("build the consumer" ${CMAKE_COMMAND} --build ${consumer})
run("run the consumer" ${consumer}/consumer_plain)
set(plain "${run_output}")
message(STATUS "consumer (default flags): ${plain}")
if(NOT plain MATCHES "consumer ok")
    message(FATAL_ERROR "unexpected output of the consumer:\n${plain}")
endif()
# Built either way; run with -mavx2 only where the CPU has AVX2 (it would be SIGILL elsewhere).
file(READ /proc/cpuinfo cpuinfo LIMIT 65536)
if(cpuinfo MATCHES "[ \t]avx2[ \t\n]" AND cpuinfo MATCHES "[ \t]fma[ \t\n]")
    run("run the -mavx2 consumer" ${consumer}/consumer_avx2)
    message(STATUS "consumer (-mavx2 -mfma): ${run_output}")
    if(NOT run_output STREQUAL plain)
        message(FATAL_ERROR "the -mavx2 consumer differs:\n${run_output}\nfrom:\n${plain}")
    endif()
endif()
