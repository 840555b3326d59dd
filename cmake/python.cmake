# Whether to build the teleopbench Python module (python/, issue 13), from TB_BUILD_PYTHON (the top CMakeLists.txt):
#   AUTO  (the default) look for Python 3 (interpreter, module headers, NumPy) and pybind11, quietly, and build the
#         module when all are there; one status line says which way it went and why;
#   ON    require them: the configure stops, naming the Debian package of whatever is missing;
#   OFF   look for nothing.
# Sets TB_PYTHON_MODULE (ON/OFF) for the top CMakeLists.txt; when ON, the Python:: and pybind11:: targets and
# Python_EXECUTABLE are those of the interpreter found.
# A build directory configured before AUTO existed holds the old option's default, TB_BUILD_PYTHON:BOOL=OFF, which
# nobody chose; it becomes AUTO. (-DTB_BUILD_PYTHON=OFF on a command line is not a BOOL entry: it stays OFF.)
get_property(tb_python_option_type CACHE TB_BUILD_PYTHON PROPERTY TYPE)
if(tb_python_option_type STREQUAL "BOOL")
  if(NOT TB_BUILD_PYTHON)
    set_property(CACHE TB_BUILD_PYTHON PROPERTY VALUE AUTO)
    set(TB_BUILD_PYTHON AUTO)
  endif()
  set_property(CACHE TB_BUILD_PYTHON PROPERTY TYPE STRING)
endif()

string(TOUPPER "${TB_BUILD_PYTHON}" tb_python_mode)
if(tb_python_mode MATCHES "^(ON|YES|TRUE|Y|1)$")
  set(tb_python_mode ON)
elseif(tb_python_mode MATCHES "^(OFF|NO|FALSE|N|0)$")
  set(tb_python_mode OFF)
elseif(NOT tb_python_mode STREQUAL "AUTO")
  message(FATAL_ERROR "TB_BUILD_PYTHON is '${TB_BUILD_PYTHON}'; expected AUTO, ON or OFF")
endif()

set(TB_PYTHON_MODULE OFF)
if(tb_python_mode STREQUAL "OFF")
  message(STATUS "teleopbench Python module: off (TB_BUILD_PYTHON=OFF; Python and pybind11 not looked for)")
  return()
endif()

# Debian's pybind11-dev, python3-dev and python3-numpy are for Debian's interpreter, /usr/bin/python3; a pyenv or
# venv python3 that comes first on PATH usually has no NumPy (or other headers), so FindPython would pick an
# interpreter the module cannot be tested with. /usr/bin/python3 is therefore the default whenever it exists;
# -DPython_EXECUTABLE=... still chooses another.
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python interpreter the teleopbench module is built for")
endif()
find_package(Python 3 QUIET COMPONENTS Interpreter Development.Module NumPy)
# pybind11's config uses the interpreter above only when all of Python was found (Python_FOUND); otherwise it would
# look for one of its own (its classic mode, which may land on another python3 and fail the configure), so then it
# is only asked whether it is there (PYBIND11_NOPYTHON): the module is not built anyway.
if(NOT Python_FOUND)
  set(PYBIND11_NOPYTHON ON)
endif()
find_package(pybind11 2.6 CONFIG QUIET)

# What is missing, each with the Debian package that provides it.
set(tb_python_missing "")
if(NOT Python_Interpreter_FOUND)
  list(APPEND tb_python_missing "a Python 3 interpreter (python3)")
else()
  if(NOT Python_Development.Module_FOUND)
    list(APPEND tb_python_missing "the Python headers for ${Python_EXECUTABLE} (python3-dev)")
  endif()
  if(NOT Python_NumPy_FOUND)
    list(APPEND tb_python_missing "NumPy for ${Python_EXECUTABLE} (python3-numpy)")
  endif()
endif()
if(NOT pybind11_FOUND)
  list(APPEND tb_python_missing "pybind11 2.6 or later (pybind11-dev)")
endif()

if(tb_python_missing)
  list(JOIN tb_python_missing ", " tb_python_missing_text)
  if(tb_python_mode STREQUAL "ON")
    message(FATAL_ERROR "TB_BUILD_PYTHON=ON, but not found: ${tb_python_missing_text}. Install the Debian packages "
                        "named (scripts/setup.sh installs them all), pass -DPython_EXECUTABLE=<the python3 they "
                        "are for>, or configure with -DTB_BUILD_PYTHON=OFF")
  endif()
  message(STATUS "teleopbench Python module: off (TB_BUILD_PYTHON=AUTO; not found: ${tb_python_missing_text})")
  return()
endif()

set(TB_PYTHON_MODULE ON)
message(STATUS "teleopbench Python module: on (TB_BUILD_PYTHON=${TB_BUILD_PYTHON}; ${Python_EXECUTABLE} "
               "${Python_VERSION}, NumPy ${Python_NumPy_VERSION}, pybind11 ${pybind11_VERSION})")
