# The Debian package: `cpack --config build/CPackConfig.cmake` (or `cmake --build build --target package`)
# writes shapekit_<version>_amd64.deb with everything `cmake --install` installs, below /usr.
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME shapekit)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_VENDOR "shapekit")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "vehicle CAD models to a learnable 3D shape space (GSNet's offline pipeline)")
set(CPACK_PACKAGE_CONTACT "shapekit maintainers <shapekit@localhost>")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)  # shapekit_<version>_<arch>.deb
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_DESCRIPTION
    "Converts vehicle CAD models to a common 1352-vertex genus-0 topology, clusters them, fits per-cluster\n"
    "PCA shape spaces and selects landmarks; the runtime blends shapes and projects landmarks with Jacobians.\n"
    "Contains the shapekit CLI, libshape with headers and CMake package, and the Python module.")
# The shared libraries' packages come from dpkg-shlibdeps on the binaries; the Python module also needs the
# interpreter it was built for (its dist-packages path is version specific) and numpy, which it imports.
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS_PRIVATE_DIRS ${PROJECT_BINARY_DIR}/lib)
# `shapekit inspect` copies Debian's three.js into every report (libshape/report/write_viewer.h).
if(SHAPEKIT_DEB_PYTHON_DEPENDS)
  set(CPACK_DEBIAN_PACKAGE_DEPENDS "${SHAPEKIT_DEB_PYTHON_DEPENDS}, libjs-three")
else()
  set(CPACK_DEBIAN_PACKAGE_DEPENDS "libjs-three")
endif()
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "python3-torch")
set(CPACK_DEBIAN_PACKAGE_SUGGESTS "libeigen3-dev, nlohmann-json3-dev")
include(CPack)
