# The `mfrt` Python module (pybind11) for studies: scene files with settings changed by
# key, renders as NumPy arrays, statistics as dicts. Built against Debian's interpreter by
# default, the one python3-numpy / python3-pytest / python3-openimageio install into
# (a pyenv or venv python earlier on PATH would lack them); override with Python_EXECUTABLE.
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter for the mfrt module")
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 CONFIG QUIET)
option(MFRT_BUILD_PYTHON "Build the mfrt Python module (needs pybind11)" ${pybind11_FOUND})
if(NOT MFRT_BUILD_PYTHON)
  return()
endif()
if(NOT pybind11_FOUND)
  find_package(pybind11 CONFIG REQUIRED)
endif()

pybind11_add_module(mfrt_python NO_EXTRAS mfrt_module.cpp)  # no LTO: a thin module, quick CI links
set_target_properties(mfrt_python PROPERTIES OUTPUT_NAME mfrt)
target_link_libraries(mfrt_python PRIVATE mfrt::scenes mfrt_warnings)
# For tests/CMakeLists.txt: where the module lands and which interpreter imports it.
set(MFRT_PYTHON_MODULE_DIR ${CMAKE_CURRENT_BINARY_DIR} PARENT_SCOPE)
set(MFRT_PYTHON_EXECUTABLE ${Python_EXECUTABLE} PARENT_SCOPE)

# Installed two ways (component "python"):
# - `pip install .` (scikit-build-core, SKBUILD): the module at the wheel's root (site-packages)
#   and the four mfrt libraries it links in site-packages/mfrt.libs/, found through RUNPATH.
# - `cmake --install`: PREFIX/lib/pythonX.Y/site-packages/mfrt*.so, linking PREFIX/lib
#   (PYTHONPATH=PREFIX/lib/pythonX.Y/site-packages).
include(GNUInstallDirs)
if(SKBUILD)
  set_target_properties(mfrt_python PROPERTIES INSTALL_RPATH "$ORIGIN/mfrt.libs")
  install(TARGETS mfrt_python LIBRARY DESTINATION . COMPONENT python)
  install(TARGETS mfrt_core mfrt_volume mfrt_accel mfrt_scenes
    LIBRARY DESTINATION mfrt.libs COMPONENT python)
  if(TARGET mfrt_image_io)  # opened from libmfrt_core's folder (core/image_io_impl.h)
    install(TARGETS mfrt_image_io LIBRARY DESTINATION mfrt.libs COMPONENT python)
  endif()
else()
  set(MFRT_PYTHON_INSTALL_DIR
    "${CMAKE_INSTALL_LIBDIR}/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/site-packages"
    CACHE PATH "Where cmake --install puts the mfrt Python module (relative to the prefix)")
  file(RELATIVE_PATH _mfrt_py_to_lib /${MFRT_PYTHON_INSTALL_DIR} /${CMAKE_INSTALL_LIBDIR})
  set_target_properties(mfrt_python PROPERTIES INSTALL_RPATH "$ORIGIN/${_mfrt_py_to_lib}")
  install(TARGETS mfrt_python LIBRARY DESTINATION ${MFRT_PYTHON_INSTALL_DIR} COMPONENT python)
endif()
