# One folder per module; every .cpp below this folder belongs to the library, so adding a module needs
# no edit here.
file(GLOB_RECURSE SHAPE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
configure_file(core/version.h.in ${PROJECT_BINARY_DIR}/include/libshape/core/version.h @ONLY)

# The public headers need only Eigen and nlohmann_json; everything else stays behind the .cpp files.
set(SHAPE_PUBLIC_DEPS Eigen3::Eigen nlohmann_json::nlohmann_json)
set(SHAPE_PRIVATE_DEPS CGAL::CGAL OpenMeshCore OpenMeshTools assimp::assimp flann::flann_cpp PkgConfig::LZ4
                       PkgConfig::STB OpenSSL::Crypto OpenMP::OpenMP_CXX Ceres::ceres opencv_core opencv_calib3d)

# Compiled once, linked twice: libshape.so (installed with its headers and CMake package, used by the CLI,
# the tests and C++ consumers) and a static archive that the Python module takes in whole, so that the
# module is self-contained wherever the .deb, `cmake --install` or `pip install` put it.
add_library(shape_objects OBJECT ${SHAPE_SOURCES})
target_include_directories(shape_objects PUBLIC ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/include)
target_compile_definitions(shape_objects PRIVATE CGAL_DISABLE_ROUNDING_MATH_CHECK)
target_link_libraries(shape_objects PUBLIC ${SHAPE_PUBLIC_DEPS} PRIVATE ${SHAPE_PRIVATE_DEPS})
target_compile_options(shape_objects PRIVATE -Wall -Wextra -Wno-unused-parameter)
# Highway's headers only (render/soft_rasterize_simd.cpp says why its library is not linked).
target_include_directories(shape_objects PRIVATE $<TARGET_PROPERTY:hwy::hwy,INTERFACE_INCLUDE_DIRECTORIES>)

add_library(shape SHARED $<TARGET_OBJECTS:shape_objects>)
add_library(shape::shape ALIAS shape)
add_library(shapekit::shape ALIAS shape)
target_include_directories(shape PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
                                        $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>
                                        $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(shape PUBLIC ${SHAPE_PUBLIC_DEPS} PRIVATE ${SHAPE_PRIVATE_DEPS})
# SONAME libshape.so.MAJOR.MINOR: before 1.0 a minor release may change the ABI.
set_target_properties(shape PROPERTIES
  VERSION ${PROJECT_VERSION}
  SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR}
  EXPORT_NAME shape
  LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/libshape.map)
# Only namespace shape is exported: the CGAL, OpenMesh, FLANN, ... template code compiled into the library
# stays local, so a consumer's own copy of those headers (another version) can neither interpose on ours nor
# be interposed by it.
target_link_options(shape PRIVATE -Wl,--version-script=${CMAKE_CURRENT_SOURCE_DIR}/libshape.map
                                  -Wl,--no-undefined)

add_library(shape_static STATIC $<TARGET_OBJECTS:shape_objects>)
target_include_directories(shape_static PUBLIC ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/include)
target_link_libraries(shape_static PUBLIC ${SHAPE_PUBLIC_DEPS} PRIVATE ${SHAPE_PRIVATE_DEPS})

# The project's small data files (data/) compiled in, so an installed binary needs no data folder.
set(SHAPEKIT_KEYPOINTS_FILE ${PROJECT_SOURCE_DIR}/data/apollocar3d_keypoints.json)
file(READ ${SHAPEKIT_KEYPOINTS_FILE} SHAPEKIT_KEYPOINTS_JSON)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${SHAPEKIT_KEYPOINTS_FILE})
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/landmarks/keypoint_names_data.h.in
               ${CMAKE_CURRENT_BINARY_DIR}/generated/libshape/landmarks/keypoint_names_data.h @ONLY)
# The interactive viewer's page, script and style (data/viewer/), written into every report.
foreach(asset html js css)
  set(SHAPEKIT_VIEWER_FILE ${PROJECT_SOURCE_DIR}/data/viewer/viewer.${asset})
  string(TOUPPER ${asset} ASSET)
  file(READ ${SHAPEKIT_VIEWER_FILE} SHAPEKIT_VIEWER_${ASSET})
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${SHAPEKIT_VIEWER_FILE})
endforeach()
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/report/viewer_assets.h.in
               ${CMAKE_CURRENT_BINARY_DIR}/generated/libshape/report/viewer_assets.h @ONLY)
# three.js is not vendored: the report copies Debian's libjs-three (three.min.js and the UMD OrbitControls)
# from this folder, or from $SHAPEKIT_THREE_DIR at run time (libshape/report/write_viewer.h).
find_path(SHAPEKIT_THREE_DIR three.min.js PATHS /usr/share/javascript/three NO_DEFAULT_PATH
          DOC "folder of three.min.js (Debian: libjs-three)")
if(NOT SHAPEKIT_THREE_DIR)
  message(STATUS "three.js not found (apt-get install libjs-three): shapekit inspect needs SHAPEKIT_THREE_DIR "
                 "at run time for its viewer")
  set(SHAPEKIT_THREE_DIR_DEFAULT "/usr/share/javascript/three")
else()
  set(SHAPEKIT_THREE_DIR_DEFAULT "${SHAPEKIT_THREE_DIR}")
endif()
set_property(SOURCE ${CMAKE_CURRENT_SOURCE_DIR}/report/write_viewer.cpp APPEND PROPERTY COMPILE_DEFINITIONS
             SHAPEKIT_THREE_DIR_DEFAULT="${SHAPEKIT_THREE_DIR_DEFAULT}")
target_include_directories(shape_objects PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
