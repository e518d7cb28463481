cmake_minimum_required(VERSION 3.20)
project(shapekit VERSION 0.7.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

option(SHAPEKIT_BUILD_TESTS "Build the GoogleTest suite" ON)
option(SHAPEKIT_BUILD_BENCHMARKS "Build the Google Benchmark targets" ON)
option(SHAPEKIT_BUILD_PYTHON "Build the pybind11 module" ON)
option(SHAPEKIT_BUILD_FUZZERS "Build only the libFuzzer harnesses and sanitized I/O tests (clang; fuzz/)" OFF)

# The toolkit's dependencies, all Debian packages (scripts/install-deps.sh).
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(CGAL REQUIRED)
find_package(OpenMesh CONFIG REQUIRED)   # CONFIG: CGAL puts its own, older FindOpenMesh on the module path
find_package(assimp REQUIRED)
find_package(flann REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(OpenMP REQUIRED)
find_package(OpenSSL REQUIRED)   # SHA-256 content hashes of the build manifest
find_package(hwy REQUIRED)       # Google Highway's headers: the soft rasterizer's SIMD kernels
find_package(PkgConfig REQUIRED)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)   # FLANN's headers need it
pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb)
find_package(Ceres 2 REQUIRED)                        # robust least squares of `shapekit fit`
find_package(OpenCV 4 REQUIRED COMPONENTS core calib3d)   # solvePnP, the fit's initialiser

# Debian's interpreter, the one python3-numpy, python3-torch and the bindings' headers belong to (a pyenv
# python3 earlier on PATH would not see them).
set(SHAPEKIT_PYTHON "/usr/bin/python3" CACHE FILEPATH "Python interpreter for the bindings and the Python tests")
if(SHAPEKIT_BUILD_FUZZERS)
  enable_testing()
  add_subdirectory(fuzz)
  return()
endif()

include(GNUInstallDirs)

add_subdirectory(libshape)
add_subdirectory(apps)

if(SHAPEKIT_BUILD_PYTHON)
  add_subdirectory(python)
endif()

# cmake --install and the Debian package (cpack): cmake/install.cmake, cmake/package.cmake.
include(cmake/install.cmake)
include(cmake/package.cmake)

if(SHAPEKIT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

if(SHAPEKIT_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
