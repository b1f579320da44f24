# FindNIfTI: Debian's NIfTI C library (libnifti2-dev: nifti2_io.h, libnifti2, libznz).
# Debian's own NIFTIConfig.cmake points at /usr/lib/libznz.so.3.0.0 instead of the multiarch
# folder, so it cannot be used; this module finds header and libraries directly.
# Defines the imported target NIfTI::nifti2 (reads and writes NIfTI-1 and NIfTI-2).
include(FindPackageHandleStandardArgs)

find_path(NIfTI_INCLUDE_DIR nifti2_io.h PATH_SUFFIXES nifti)
find_library(NIfTI_LIBRARY NAMES nifti2)
find_library(NIfTI_ZNZ_LIBRARY NAMES znz)
find_package(ZLIB QUIET)

find_package_handle_standard_args(NIfTI
  REQUIRED_VARS NIfTI_LIBRARY NIfTI_ZNZ_LIBRARY NIfTI_INCLUDE_DIR)

if(NIfTI_FOUND AND NOT TARGET NIfTI::nifti2)
  add_library(NIfTI::znz UNKNOWN IMPORTED)
  set_target_properties(NIfTI::znz PROPERTIES IMPORTED_LOCATION "${NIfTI_ZNZ_LIBRARY}")
  if(ZLIB_FOUND)
    set_property(TARGET NIfTI::znz PROPERTY INTERFACE_LINK_LIBRARIES ZLIB::ZLIB)
  endif()
  add_library(NIfTI::nifti2 UNKNOWN IMPORTED)
  set_target_properties(NIfTI::nifti2 PROPERTIES
    IMPORTED_LOCATION "${NIfTI_LIBRARY}"
    INTERFACE_INCLUDE_DIRECTORIES "${NIfTI_INCLUDE_DIR}"
    INTERFACE_LINK_LIBRARIES "NIfTI::znz;m")
endif()
mark_as_advanced(NIfTI_INCLUDE_DIR NIfTI_LIBRARY NIfTI_ZNZ_LIBRARY)
