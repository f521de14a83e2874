# The Python module's tests: Debian's pytest, one ctest test per file, run against the module
# in the build tree. pytest exits 5 when it collects no test, so ctest fails then as well.
if(NOT TARGET tetcast_python)
    return()
endif()
execute_process(COMMAND ${TETCAST_PYTHON_EXECUTABLE} -c "import pytest"
                RESULT_VARIABLE _tetcast_no_pytest OUTPUT_QUIET ERROR_QUIET)
if(_tetcast_no_pytest)
    message(WARNING "tetcast: pytest missing for ${TETCAST_PYTHON_EXECUTABLE} (Debian: python3-pytest); "
                    "the Python tests will fail")
endif()
set(_tetcast_py_tmp ${CMAKE_CURRENT_BINARY_DIR}/tmp)
file(MAKE_DIRECTORY ${_tetcast_py_tmp})
set(_tetcast_py_env
    "PYTHONPATH=${PROJECT_BINARY_DIR}/python"
    "PYTHONDONTWRITEBYTECODE=1"
    "TETCAST_TEST_TMP=${_tetcast_py_tmp}"
    "TETCAST_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
if(TARGET tetcast_tool)
    list(APPEND _tetcast_py_env "TETCAST_TOOL=$<TARGET_FILE:tetcast_tool>")
endif()
# A sanitizer build's module needs the ASan runtime loaded before anything else, and Debian's
# python is not linked with it: preload it (scripts/sanitize.sh runs these tests this way).
# libstdc++ too: ASan finds the real __cxa_throw when it starts, and python loads libstdc++
# only with the module, so the first exception the module threw stopped the process
# ("CHECK failed: ... real___cxa_throw != 0").
# No leak check there: CPython, numpy and VTK keep their objects to the end of the process,
# and the interpreter's frames, built without frame pointers, give one-frame stacks that no
# suppression can tell from the module's. ASan's other checks and UBSan stay on; the C++
# tests check the library and the tool for leaks.
if(TETCAST_SANITIZE MATCHES "address")
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libasan.so
                    OUTPUT_VARIABLE _tetcast_asan_rt OUTPUT_STRIP_TRAILING_WHITESPACE)
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libstdc++.so
                    OUTPUT_VARIABLE _tetcast_cxx_rt OUTPUT_STRIP_TRAILING_WHITESPACE)
    list(APPEND _tetcast_py_env "LD_PRELOAD=${_tetcast_asan_rt}:${_tetcast_cxx_rt}"
         "LSAN_OPTIONS=detect_leaks=0")
endif()
foreach(name mesh render interrupt exr import install example vtk_corpus pvtu)
    add_test(NAME python_${name}
        COMMAND ${TETCAST_PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider
                --basetemp=${_tetcast_py_tmp}/${name}
                ${CMAKE_CURRENT_SOURCE_DIR}/test_${name}.py
        WORKING_DIRECTORY ${_tetcast_py_tmp})
    set_tests_properties(python_${name} PROPERTIES
        ENVIRONMENT "${_tetcast_py_env}"
        TIMEOUT 180
        LABELS python
        FAIL_REGULAR_EXPRESSION "no tests ran")
endforeach()
# The install test installs the python component into a scratch prefix.
set_property(TEST python_install APPEND PROPERTY ENVIRONMENT
    "TETCAST_BUILD_DIR=${PROJECT_BINARY_DIR}"
    "TETCAST_CMAKE=${CMAKE_COMMAND}"
    "TETCAST_PYTHON_INSTALL_DIR=${TETCAST_PYTHON_INSTALL_DIR}")
