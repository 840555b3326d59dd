# Debian packages through CPack: `cpack -G DEB` in a build directory writes
#   teleopbench_<version>_<arch>.deb      the binary, its data and the Python module (the Runtime install component),
#   teleopbench-dev_<version>_<arch>.deb  the headers, static libraries, CMake config and .pc files (Development),
# both installing under /usr. tests/install/deb_package_test.sh builds, installs and runs them.
set(TB_PACKAGE_MAINTAINER "teleopbench maintainers <maintainers@users.noreply.teleopbench.example>"
    CACHE STRING "The Maintainer field of the .deb packages")

set(CPACK_PACKAGE_NAME teleopbench)
set(CPACK_PACKAGE_VENDOR "teleopbench")
set(CPACK_PACKAGE_CONTACT "${TB_PACKAGE_MAINTAINER}")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_GENERATOR DEB)

set(CPACK_DEB_COMPONENT_INSTALL ON)
set(CPACK_COMPONENTS_ALL Runtime Development)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_MAINTAINER "${TB_PACKAGE_MAINTAINER}")
set(CPACK_DEBIAN_PACKAGE_SECTION science)

# Runtime: dpkg-shlibdeps reads what the binary links (MuJoCo, yaml-cpp, urdfdom, libav, NLopt, zstd, lz4, stb,
# libstdc++, ...). Two things it cannot see are added by hand: the OSMesa backend, which gl_context.cc dlopens
# (libOSMesa.so.8) for the default video, and gnuplot, which `teleopbench run` spawns for its default plots. EGL
# (--gl egl) is only recommended.
set(CPACK_DEBIAN_RUNTIME_PACKAGE_NAME teleopbench)
set(CPACK_DEBIAN_RUNTIME_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_RUNTIME_PACKAGE_DEPENDS "libosmesa6, gnuplot-nox")
# The Python module (python/CMakeLists.txt installs it under lib/python3/dist-packages) links no libpython, so
# dpkg-shlibdeps sees only the C and C++ libraries. Added by hand: the Python it was built for (a module named
# teleopbench.cpython-311-<arch>.so loads only in Python 3.11, hence the range, written as dh_python3 writes it) and
# NumPy, whose arrays the module takes and returns.
if(TB_PYTHON_MODULE)
  math(EXPR tb_python_next_minor "${Python_VERSION_MINOR} + 1")
  string(APPEND CPACK_DEBIAN_RUNTIME_PACKAGE_DEPENDS
         ", python3 (>= ${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}~)"
         ", python3 (<< ${Python_VERSION_MAJOR}.${tb_python_next_minor}), python3-numpy")
endif()
set(CPACK_DEBIAN_RUNTIME_PACKAGE_RECOMMENDS "libegl1, libegl-mesa0, libgl1-mesa-dri")
# Each description's first line is its package's synopsis (CPACK_PACKAGE_DESCRIPTION_SUMMARY is left unset: CPack
# would put it in front of both).
set(CPACK_COMPONENT_RUNTIME_DESCRIPTION
    "MuJoCo-in-the-loop testbench for teleoperation retargeting\nteleopbench drives a simulated SO-101 follower (from a leader arm, a recording or an XR stream) through\na re-implementation of Isaac Teleop's retargeting engine and scores the tracking.")

# Development: what the exported config (teleopbenchConfig.cmake) finds and the .pc files require, since the
# static libraries need every dependency again at the embedder's link; and the runtime package of the same version,
# whose scenes and URDFs (share/teleopbench) an embedder loads.
set(tb_dev_depends "teleopbench (= ${PROJECT_VERSION})" pkg-config ${TB_DEV_DEB_DEPENDS})  # install_libraries.cmake
list(JOIN tb_dev_depends ", " CPACK_DEBIAN_DEVELOPMENT_PACKAGE_DEPENDS)
set(CPACK_DEBIAN_DEVELOPMENT_PACKAGE_NAME teleopbench-dev)
set(CPACK_DEBIAN_DEVELOPMENT_PACKAGE_SECTION libdevel)
set(CPACK_COMPONENT_DEVELOPMENT_DESCRIPTION
    "teleopbench engine libraries and headers (static, C++20)\nfind_package(teleopbench CONFIG) gives teleopbench::retarget, ::devices, ::sim and the other\nlibraries; pkg-config gives teleopbench and teleopbench-<library>.")

include(CPack)
