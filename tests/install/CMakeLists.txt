# Installs this build tree into a scratch prefix, then configures, builds and runs the
# standalone consumer examples/find_package against it (issue 2). Needs the whole tree built
# (cmake --install installs every target), as the test suite does.
add_test(NAME install_find_package
    COMMAND ${CMAKE_COMMAND}
        -DBUILD_DIR=${PROJECT_BINARY_DIR}
        -DEXAMPLE_DIR=${PROJECT_SOURCE_DIR}/examples/find_package
        -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/work
        -DGENERATOR=${CMAKE_GENERATOR}
        -DCXX=${CMAKE_CXX_COMPILER}
        -DBUILD_TYPE=${CMAKE_BUILD_TYPE}
        -P ${CMAKE_CURRENT_SOURCE_DIR}/install_consumer.cmake)
set_tests_properties(install_find_package PROPERTIES TIMEOUT 300 LABELS install)
