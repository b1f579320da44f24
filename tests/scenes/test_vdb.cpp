// The only test translation unit that includes OpenVDB (it is slow to compile).
#include "tests/scenes/test_vdb.h"

#include <openvdb/openvdb.h>

namespace mfrt::testing {

void writeTestVdb(const std::string& path) {
  openvdb::initialize();
  auto density = openvdb::FloatGrid::create(0.0f);
  density->setName("density");
  auto temperature = openvdb::FloatGrid::create(0.0f);
  temperature->setName("temperature");
  auto a = density->getAccessor();
  auto b = temperature->getAccessor();
  for (int z = 0; z < 4; ++z)
    for (int y = 0; y < 4; ++y)
      for (int x = 0; x < 4; ++x) {
        a.setValue(openvdb::Coord(x, y, z), 1.0f);
        b.setValue(openvdb::Coord(x, y, z), 0.5f);
      }
  openvdb::io::File file(path);
  file.write({density, temperature});
  file.close();
}

}  // namespace mfrt::testing
