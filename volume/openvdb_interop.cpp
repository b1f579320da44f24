// See openvdb_interop.h. A caller's grid is registered with the builder as the only grid of
// a pseudo-file "memory:<field>", then added like a file grid at index 0, so in-memory grids
// get exactly the file path's conversions and checks and no second code path exists.
#include "volume/openvdb_interop.h"

#include "core/errors.h"
#include "volume/volume_impl.h"

namespace mfrt::volume {

std::size_t addGridField(VolumeBuilder& builder, openvdb::GridBase::ConstPtr grid, FieldDesc desc) {
  const std::string what = "field '" + desc.name + "'";
  if (!grid) throw SceneError(what + ": the grid is null");
  if (!desc.file.empty() || !desc.grid.empty() || desc.gridIndex || desc.procedural ||
      !desc.from.empty())
    throw SceneError(what + ": an in-memory grid is the field's source; leave file, grid, "
                            "gridIndex, procedural and from empty");
  initializeOpenVdb();
  desc.file = "memory:" + desc.name;
  desc.gridIndex = 0;
  // The builder stores grids as non-const pointers but never modifies them.
  VolumeBuilderAccess::registerGrids(builder, desc.file,
                                     {openvdb::ConstPtrCast<openvdb::GridBase>(grid)});
  return builder.add(desc);
}

std::shared_ptr<const Volume> volumeFromGrids(
    const std::vector<std::pair<std::string, openvdb::GridBase::ConstPtr>>& grids) {
  VolumeBuilder builder;
  for (const auto& [name, grid] : grids) {
    FieldDesc desc;
    desc.name = name;
    addGridField(builder, grid, desc);
  }
  return builder.build();
}

}  // namespace mfrt::volume
