# The teleopbench Python module (issue 13): Isaac Teleop's retargeting graph API on the C++ engine. Built when
# cmake/python.cmake found Python (Debian's /usr/bin/python3 unless -DPython_EXECUTABLE says otherwise), NumPy and
# pybind11 (TB_BUILD_PYTHON, the top CMakeLists.txt); importable from the build tree with
#   PYTHONPATH=<build>/python /usr/bin/python3 -c 'import teleopbench'

pybind11_add_module(teleopbench_python module.cc values.cc combiner.cc tensor_group.cc run.cc)
# The CLI owns the target name teleopbench; the module file is still teleopbench.<abi>.so.
set_target_properties(teleopbench_python PROPERTIES OUTPUT_NAME teleopbench
                                                    LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
# tb::cli: run() is `teleopbench run`'s own code (sim/cli/run_command.h); load_mcap() reads through tb::replay.
target_link_libraries(teleopbench_python PRIVATE tb::pipeline tb::cli tb::replay nlohmann_json::nlohmann_json)
tb_configure_target(teleopbench_python)

# For tests/CMakeLists.txt, which runs the Python tests with the interpreter the module was built for.
set(TB_PYTHON_EXECUTABLE ${Python_EXECUTABLE} PARENT_SCOPE)

# `cmake --install` puts the module (and its type stubs, once python/teleopbench.pyi exists) in the prefix's
# site-packages, in the Runtime component, so in the teleopbench .deb (cmake/packaging.cmake). The default is Debian's
# layout, lib/python3/dist-packages: under /usr (the .deb) that folder is on Debian's python3 sys.path for every
# python3.x, where Debian's own modules are (Debian Python Policy, "Module Path"). Under another prefix, put
# <prefix>/lib/python3/dist-packages on PYTHONPATH, or set this variable (e.g. lib/python3.11/dist-packages for
# /usr/local, which Debian's python3 also searches).
set(TB_PYTHON_INSTALL_DIR lib/python3/dist-packages CACHE STRING
    "Where `cmake --install` puts the teleopbench Python module, relative to the install prefix")
install(TARGETS teleopbench_python LIBRARY DESTINATION ${TB_PYTHON_INSTALL_DIR} COMPONENT Runtime)
install(FILES teleopbench.pyi DESTINATION ${TB_PYTHON_INSTALL_DIR} COMPONENT Runtime OPTIONAL)
