# libFuzzer harnesses and the sanitized I/O and runtime tests (scripts/fuzz.sh), in a build folder of their
# own configured with clang:
#   cmake -S . -B build-fuzz -DCMAKE_CXX_COMPILER=clang++ -DSHAPEKIT_BUILD_FUZZERS=ON
# Only the readers are built (libshape/io, core, runtime and the library sources they and the tests include),
# with AddressSanitizer and UndefinedBehaviorSanitizer; the rest of the toolkit is not needed and not built.
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "SHAPEKIT_BUILD_FUZZERS needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
endif()

set(SAN_FLAGS -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g -O1)
# The readers and the runtime, and whatever library sources they, the harness and the sanitized tests below
# include (cmake/SourceClosure.cmake): the list follows the code, so the loader reading a new module needs
# no edit here.
set(SAN_TESTS test_io test_npy test_annotations test_runtime test_fuzz_regressions)
file(GLOB FUZZ_SEEDS CONFIGURE_DEPENDS
  ${PROJECT_SOURCE_DIR}/libshape/io/*.cpp
  ${PROJECT_SOURCE_DIR}/libshape/core/*.cpp
  ${PROJECT_SOURCE_DIR}/libshape/runtime/*.cpp)
list(APPEND FUZZ_SEEDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_harness.cpp ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_targets.h)
foreach(name ${SAN_TESTS})
  list(APPEND FUZZ_SEEDS ${PROJECT_SOURCE_DIR}/tests/${name}.cpp)
endforeach()
include(${PROJECT_SOURCE_DIR}/cmake/SourceClosure.cmake)
shapekit_source_closure(FUZZ_LIB_SOURCES ${FUZZ_SEEDS})
# The generated headers, as libshape/CMakeLists.txt makes them.
configure_file(${PROJECT_SOURCE_DIR}/libshape/core/version.h.in
               ${PROJECT_BINARY_DIR}/include/libshape/core/version.h @ONLY)
file(READ ${PROJECT_SOURCE_DIR}/data/apollocar3d_keypoints.json SHAPEKIT_KEYPOINTS_JSON)
configure_file(${PROJECT_SOURCE_DIR}/libshape/landmarks/keypoint_names_data.h.in
               ${PROJECT_BINARY_DIR}/include/libshape/landmarks/keypoint_names_data.h @ONLY)
add_library(shape_io_san STATIC ${FUZZ_LIB_SOURCES})
target_include_directories(shape_io_san PUBLIC ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/include)
target_compile_definitions(shape_io_san PUBLIC SHAPEKIT_VERSION="${PROJECT_VERSION}")
target_compile_options(shape_io_san PUBLIC ${SAN_FLAGS} PRIVATE -fsanitize=fuzzer-no-link)
target_link_options(shape_io_san PUBLIC -fsanitize=address,undefined)
target_link_libraries(shape_io_san PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json PRIVATE assimp::assimp)

set(FUZZ_TARGETS obj apollo_json ply off stl assimp npy annotations car_models intrinsics bundle)
foreach(t ${FUZZ_TARGETS})
  add_executable(fuzz_${t} fuzz_harness.cpp fuzz_targets.h)
  target_compile_definitions(fuzz_${t} PRIVATE SHAPEKIT_FUZZ_TARGET="${t}")
  target_compile_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(fuzz_${t} PRIVATE shape_io_san)
endforeach()
add_custom_target(fuzzers)
foreach(t ${FUZZ_TARGETS})
  add_dependencies(fuzzers fuzz_${t})
endforeach()

# The I/O and runtime tests, sanitized. They run through CTest in this folder (scripts/fuzz.sh).
find_package(GTest REQUIRED)
include(GoogleTest)
set(SHAPEKIT_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared" CACHE PATH "the read-only shared data folder")
foreach(name ${SAN_TESTS})
  add_executable(san_${name} ${PROJECT_SOURCE_DIR}/tests/${name}.cpp)
  target_link_libraries(san_${name} PRIVATE shape_io_san GTest::gtest GTest::gtest_main)
  target_compile_definitions(san_${name} PRIVATE
    SHAPEKIT_SHARED_DIR="${SHAPEKIT_SHARED_DIR}"
    SHAPEKIT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    SHAPEKIT_CLI="shapekit-not-built-here"
    SHAPEKIT_PYTHON="${SHAPEKIT_PYTHON}")
  add_dependencies(fuzzers san_${name})
  gtest_discover_tests(san_${name} TEST_PREFIX san. DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endforeach()
