# A project outside the tetcast tree that uses the optional component mpi of an installed
# tetcast (tests/install runs it under mpirun against a fresh install).
cmake_minimum_required(VERSION 3.20)
project(tetcast_mpi_consumer LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(tetcast 0.1 REQUIRED COMPONENTS mpi)

add_executable(mpi_consumer main.cpp)
target_link_libraries(mpi_consumer PRIVATE tetcast::mpi)
