# A project outside the tetcast tree: it only needs an installed tetcast, found with
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=/path/to/tetcast/prefix
cmake_minimum_required(VERSION 3.20)
project(tetcast_find_package_example LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

# Brings in tetcast::core, tetcast::render (and tetcast::tetgen when it was built), plus the
# dependencies their link interfaces name.
find_package(tetcast 0.1 REQUIRED)

add_executable(find_package_example main.cpp)
# render is not used by main.cpp; linking it checks that its link interface resolves.
target_link_libraries(find_package_example PRIVATE tetcast::core tetcast::render)
