// See grid_files.h.
#include "tests/volume/grid_files.h"

#include <openvdb/openvdb.h>

namespace mfrt::testing {
namespace {

template <class GridT, class F>
typename GridT::Ptr makeGrid(const std::string& name, double voxel, openvdb::Coord lo,
                             openvdb::Coord hi, F value) {
  auto g = GridT::create(typename GridT::ValueType(value(0, 0, 0) * 0));
  g->setName(name);
  g->setTransform(openvdb::math::Transform::createLinearTransform(voxel));
  auto acc = g->getAccessor();
  for (int z = lo.z(); z <= hi.z(); ++z)
    for (int y = lo.y(); y <= hi.y(); ++y)
      for (int x = lo.x(); x <= hi.x(); ++x) acc.setValue(openvdb::Coord(x, y, z), value(x, y, z));
  return g;
}

}  // namespace

void writeMultiGridVdb(const std::string& path) {
  openvdb::initialize();
  const openvdb::Coord lo(0, 0, 0), hi(3, 3, 3);
  openvdb::GridPtrVec grids;
  grids.push_back(makeGrid<openvdb::FloatGrid>("density", 0.5, lo, hi, [](int, int, int) { return 2.0f; }));
  grids.push_back(makeGrid<openvdb::DoubleGrid>("temperature", 0.5, lo, hi, [](int, int, int) { return 0.25; }));
  grids.push_back(makeGrid<openvdb::Int32Grid>("labels", 0.5, lo, hi, [](int x, int, int) { return x + 1; }));
  grids.push_back(makeGrid<openvdb::Int64Grid>("packed", 0.5, lo, hi, [](int, int, int) { return std::int64_t(0xABCD); }));
  auto flag = openvdb::BoolGrid::create(false);
  flag->setName("flag");
  flag->setTransform(openvdb::math::Transform::createLinearTransform(0.5));
  flag->fill(openvdb::CoordBBox(lo, hi), true, true);
  grids.push_back(flag);
  auto vel = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
  vel->setName("velocity");
  vel->setTransform(openvdb::math::Transform::createLinearTransform(0.5));
  vel->tree().setValue(openvdb::Coord(1, 1, 1), openvdb::Vec3s(3.0f, -4.0f, 0.0f));
  grids.push_back(vel);
  grids.push_back(makeGrid<openvdb::FloatGrid>("dup", 0.5, lo, hi, [](int, int, int) { return 1.0f; }));
  grids.push_back(makeGrid<openvdb::FloatGrid>("dup", 0.5, lo, hi, [](int, int, int) { return 3.0f; }));
  openvdb::io::File file(path);
  file.write(grids);
  file.close();
}

void writeSamplingVdb(const std::string& path) {
  openvdb::initialize();
  openvdb::GridPtrVec grids;
  grids.push_back(makeGrid<openvdb::FloatGrid>("ramp", 1.0, {0, -1, -1}, {3, 2, 2},
                                               [](int x, int, int) { return 10.0f * float(x); }));
  grids.push_back(makeGrid<openvdb::FloatGrid>("edge", 1.0, {0, -1, -1}, {1, 2, 2},
                                               [](int x, int, int) { return x == 0 ? 0.0f : 100.0f; }));
  grids.push_back(makeGrid<openvdb::Int32Grid>("label", 1.0, {0, -1, -1}, {1, 2, 2},
                                               [](int x, int, int) { return x == 0 ? 1 : 2; }));
  openvdb::io::File file(path);
  file.write(grids);
  file.close();
}

void writeMismatchedVdb(const std::string& path) {
  openvdb::initialize();
  openvdb::GridPtrVec grids;
  grids.push_back(makeGrid<openvdb::FloatGrid>("a", 1.0, {0, 0, 0}, {1, 1, 1}, [](int, int, int) { return 1.0f; }));
  grids.push_back(makeGrid<openvdb::FloatGrid>("b", 2.0, {0, 0, 0}, {1, 1, 1}, [](int, int, int) { return 1.0f; }));
  openvdb::io::File file(path);
  file.write(grids);
  file.close();
}

}  // namespace mfrt::testing
