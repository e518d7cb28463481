# The pybind11 module `shapekit` (libshape/runtime bindings), written to ${CMAKE_BINARY_DIR}/python so that
# `PYTHONPATH=build/python /usr/bin/python3 -c "import shapekit"` works from the build tree. It is built for
# ${SHAPEKIT_PYTHON} (Debian's interpreter, whose numpy and torch the callers use).
set(Python3_EXECUTABLE ${SHAPEKIT_PYTHON})
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 2.6 CONFIG REQUIRED)

# The CLI already owns the target name `shapekit`; the module keeps it as its file name.
pybind11_add_module(shapekit_python MODULE shapekit_module.cpp)
set_target_properties(shapekit_python PROPERTIES
  OUTPUT_NAME shapekit
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
target_link_libraries(shapekit_python PRIVATE shape::shape)
