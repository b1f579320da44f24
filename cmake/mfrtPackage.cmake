# The installable package: `cmake --install build --prefix P` puts the module libraries in
# P/lib, the public headers in P/include/mfrt/<module>/ (included as "scenes/mfrt.h", the
# same spelling as inside the tree) and an exported CMake package in P/lib/cmake/mfrt, so a
# consumer writes find_package(mfrt CONFIG) + target_link_libraries(app PRIVATE mfrt::mfrt).
#
# The libraries are shared: FindOpenVDB sets BUILD_SHARED_LIBS ON for the whole project, and
# the package keeps that on purpose -- private dependencies (OpenVDB, Embree, TBB,
# OpenImageIO, assimp) then stay truly private: a consumer neither compiles against
# nor links them, only the mfrt libraries (glm and nlohmann_json are public: they appear in
# mfrt headers; OpenVDB only through mfrt::openvdb). The Python module and any consumer in
# one process share one copy of mfrt. The installed libraries find each other through
# RUNPATH $ORIGIN. A static build (BUILD_SHARED_LIBS OFF after find_package(OpenVDB))
# exports its private dependencies as $<LINK_ONLY:...>, and the config then finds them too.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

# Umbrella over the modules. `mfrt` is the executable's name, hence mfrt_all -> mfrt::mfrt.
add_library(mfrt_all INTERFACE)
target_link_libraries(mfrt_all INTERFACE mfrt_core mfrt_volume mfrt_accel mfrt_scenes)
add_library(mfrt::mfrt ALIAS mfrt_all)

# For volume/openvdb_interop.h (volumes from in-memory grids): the one public header that
# speaks OpenVDB, so OpenVDB becomes a public dependency only of the programs that ask.
add_library(mfrt_openvdb INTERFACE)
target_link_libraries(mfrt_openvdb INTERFACE mfrt_volume OpenVDB::openvdb)
add_library(mfrt::openvdb ALIAS mfrt_openvdb)

set_target_properties(mfrt_all PROPERTIES EXPORT_NAME mfrt)
set_target_properties(mfrt_openvdb PROPERTIES EXPORT_NAME openvdb)
set_target_properties(mfrt_core PROPERTIES EXPORT_NAME core)
set_target_properties(mfrt_volume PROPERTIES EXPORT_NAME volume)
set_target_properties(mfrt_accel PROPERTIES EXPORT_NAME accel)
set_target_properties(mfrt_scenes PROPERTIES EXPORT_NAME scenes)
set_target_properties(mfrt_warnings PROPERTIES EXPORT_NAME warnings)  # link-only, no flags leak

set(MFRT_CMAKE_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/mfrt)
file(RELATIVE_PATH _mfrt_bin_to_lib /${CMAKE_INSTALL_BINDIR} /${CMAKE_INSTALL_LIBDIR})
set_target_properties(mfrt_core mfrt_volume mfrt_accel mfrt_scenes PROPERTIES INSTALL_RPATH "$ORIGIN")
set_target_properties(mfrt PROPERTIES INSTALL_RPATH "$ORIGIN/${_mfrt_bin_to_lib}")
get_target_property(_mfrt_type mfrt_scenes TYPE)
if(_mfrt_type STREQUAL "STATIC_LIBRARY")
  set(MFRT_STATIC_LIBS ON)
else()
  set(MFRT_STATIC_LIBS OFF)
endif()

install(TARGETS mfrt_core mfrt_volume mfrt_accel mfrt_scenes mfrt_all mfrt_openvdb mfrt_warnings
  EXPORT mfrtTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS mfrt RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# Opened by mfrt_core at run time from its own folder (core/image_io_impl.h); not linked.
if(TARGET mfrt_image_io)
  install(TARGETS mfrt_image_io LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
endif()
# `mfrt study` plots with this script, found next to the installed executable (bin/../share/mfrt).
install(FILES tools/plot_study.py DESTINATION ${CMAKE_INSTALL_DATADIR}/mfrt)
# Public headers only: *_impl.h are private to their module's .cpp files (OpenVDB, Embree).
install(DIRECTORY core volume accel scenes
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/mfrt
  FILES_MATCHING PATTERN "*.h" PATTERN "*_impl.h" EXCLUDE
  PATTERN "volume_convert.h" EXCLUDE PATTERN "image_formats.h" EXCLUDE)  # mfrt::convert is the tool's, not installed
install(EXPORT mfrtTargets NAMESPACE mfrt:: DESTINATION ${MFRT_CMAKE_INSTALL_DIR})

# Where OpenVDB's Find module was found here, so the config can locate it again.
find_file(MFRT_FIND_OPENVDB_MODULE FindOpenVDB.cmake PATHS ${CMAKE_MODULE_PATH} NO_DEFAULT_PATH)
mark_as_advanced(MFRT_FIND_OPENVDB_MODULE)
get_filename_component(MFRT_OPENVDB_MODULE_DIR "${MFRT_FIND_OPENVDB_MODULE}" DIRECTORY)

configure_package_config_file(cmake/mfrtConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/mfrtConfig.cmake
  INSTALL_DESTINATION ${MFRT_CMAKE_INSTALL_DIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/mfrtConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES
  ${CMAKE_CURRENT_BINARY_DIR}/mfrtConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/mfrtConfigVersion.cmake
  DESTINATION ${MFRT_CMAKE_INSTALL_DIR})
