# The install test's consumer (install_consumer.cmake): every installed tetcast header in one
# translation unit, built twice against the installed package, once with -mavx2 -mfma and
# once with the compiler's default flags. Both must compile, link and render the same bits:
# the library dispatches its kernels at run time, whatever flags its consumer uses.
cmake_minimum_required(VERSION 3.20)
project(tetcast_install_consumer LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(tetcast 0.1 REQUIRED)
if(NOT TETCAST_INCLUDE_DIR)
    message(FATAL_ERROR "set TETCAST_INCLUDE_DIR to the installed include directory")
endif()

file(GLOB_RECURSE headers RELATIVE ${TETCAST_INCLUDE_DIR} ${TETCAST_INCLUDE_DIR}/tetcast/*.h)
list(SORT headers)
# tetcast/mpi/ needs MPI: only where the package's component mpi was found.
if(NOT TARGET tetcast::mpi)
    list(FILTER headers EXCLUDE REGEX "^tetcast/mpi/")
endif()
set(text "// Generated: every installed tetcast header.\n#pragma once\n")
foreach(h IN LISTS headers)
    string(APPEND text "#include <${h}>\n")
endforeach()
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/generated/all_tetcast_headers.h "${text}")

set(libs tetcast::core tetcast::render)
foreach(t surface vdb tetgen mpi)
    if(TARGET tetcast::${t})
        list(APPEND libs tetcast::${t})
    endif()
endforeach()
foreach(variant plain avx2)
    add_executable(consumer_${variant} main.cpp)
    target_include_directories(consumer_${variant} PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
    target_link_libraries(consumer_${variant} PRIVATE ${libs})
endforeach()
target_compile_options(consumer_avx2 PRIVATE -mavx2 -mfma)
