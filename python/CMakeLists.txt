# The Python module `tetcast` (pybind11 + numpy): a package folder holding the compiled
# extension (tetcast/tetcast.cpython-*.so) and a pure-Python __init__.py with helpers.
# In the build tree:   export PYTHONPATH=<build>/python
# In the install tree: <prefix>/${TETCAST_PYTHON_INSTALL_DIR} (Debian's /usr/lib/python3/dist-packages
# when the prefix is /usr).
# Debian's interpreter has numpy; configure with -DPython_EXECUTABLE=/usr/bin/python3.
find_package(Python 3 COMPONENTS Interpreter Development.Module NumPy)
find_package(pybind11 2.6 CONFIG)
if(NOT Python_FOUND OR NOT Python_NumPy_FOUND OR NOT pybind11_FOUND)
    message(WARNING "tetcast: Python module not built (needs Python 3 with numpy and pybind11; "
                    "pass -DPython_EXECUTABLE=/usr/bin/python3)")
    return()
endif()

set(TETCAST_PYTHON_INSTALL_DIR "lib/python3/dist-packages" CACHE PATH
    "Where `cmake --install` puts the tetcast Python package, relative to the prefix")
set(TETCAST_PYTHON_PACKAGE_DIR ${CMAKE_CURRENT_BINARY_DIR}/tetcast)

pybind11_add_module(tetcast_python MODULE NO_EXTRAS
    src/module.cpp
    src/mesh_bindings.cpp
    src/render_bindings.cpp
    src/import_bindings.cpp)
set_target_properties(tetcast_python PROPERTIES
    OUTPUT_NAME tetcast
    LIBRARY_OUTPUT_DIRECTORY ${TETCAST_PYTHON_PACKAGE_DIR})
target_link_libraries(tetcast_python PRIVATE tetcast_render tetcast_core nlohmann_json::nlohmann_json
    tetcast_flags)
target_include_directories(tetcast_python PRIVATE src)
if(TARGET tetcast_surface AND TARGET tetcast_tetgen)
    target_link_libraries(tetcast_python PRIVATE tetcast_surface tetcast_tetgen)
    target_compile_definitions(tetcast_python PRIVATE TETCAST_PY_HAVE_MESH2TET)
endif()
if(TARGET tetcast_vdb)
    target_link_libraries(tetcast_python PRIVATE tetcast_vdb)
    target_compile_definitions(tetcast_python PRIVATE TETCAST_PY_HAVE_VDB2TET)
endif()

# The pure-Python part of the package, copied next to the extension on every build.
set(TETCAST_PYTHON_SOURCES tetcast/__init__.py)
foreach(f ${TETCAST_PYTHON_SOURCES})
    add_custom_command(TARGET tetcast_python POST_BUILD
        COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/${f}
                ${CMAKE_CURRENT_BINARY_DIR}/${f}
        VERBATIM)
endforeach()

install(TARGETS tetcast_python LIBRARY DESTINATION ${TETCAST_PYTHON_INSTALL_DIR}/tetcast
        COMPONENT python)
install(FILES ${TETCAST_PYTHON_SOURCES} DESTINATION ${TETCAST_PYTHON_INSTALL_DIR}/tetcast
        COMPONENT python)

# For tests/python: the interpreter the module was built for.
set(TETCAST_PYTHON_EXECUTABLE ${Python_EXECUTABLE} CACHE INTERNAL "Interpreter of the tetcast module")
