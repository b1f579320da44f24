// Private to volume/*.cpp: the OpenVDB grid behind a VolumeGrid. Including this header
// pulls in OpenVDB; never include it from a header outside volume/.
#pragma once

#include <openvdb/openvdb.h>

#include "volume/volume_grid.h"

namespace mfrt::volume {

struct VolumeGrid::Impl {
  openvdb::FloatGrid::ConstPtr grid;
};

/// Initialises OpenVDB once per process (thread-safe).
void initializeOpenVdb();

}  // namespace mfrt::volume
