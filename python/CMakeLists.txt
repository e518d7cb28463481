# The pybind11 module `shapekit` (libshape/runtime bindings); filled in by the runtime module.
