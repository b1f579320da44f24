// See grid_files.h.
#include "tests/volume/grid_files.h"

#include <openvdb/openvdb.h>
#include <openvdb/tools/Interpolation.h>

#include <cmath>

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

namespace {
/// The linear colour field of writeLatticeVdbs at world point (x, y, z), in [0.2, 0.8] on [-1.3, 1.3]^3.
double latticeColour(const openvdb::Vec3d& p) { return 0.5 + 0.09 * p.x() + 0.07 * p.y() - 0.06 * p.z(); }

/// A float grid named `name` holding f(world point) at every voxel centre of `transform` whose
/// world point lies in [-1.3, 1.3]^3, all active.
openvdb::FloatGrid::Ptr linearGrid(const std::string& name, const openvdb::math::Transform::Ptr& transform) {
  auto grid = openvdb::FloatGrid::create(0.0f);
  grid->setName(name);
  grid->setTransform(transform);
  const openvdb::Vec3d lo = transform->worldToIndex(openvdb::Vec3d(-1.3)),
                       hi = transform->worldToIndex(openvdb::Vec3d(1.3));
  auto acc = grid->getAccessor();
  for (int z = int(std::ceil(lo.z())); z <= int(std::floor(hi.z())); ++z)
    for (int y = int(std::ceil(lo.y())); y <= int(std::floor(hi.y())); ++y)
      for (int x = int(std::ceil(lo.x())); x <= int(std::floor(hi.x())); ++x)
        acc.setValue(openvdb::Coord(x, y, z), float(latticeColour(transform->indexToWorld(openvdb::Coord(x, y, z)))));
  return grid;
}

void writeGrid(const std::string& path, const openvdb::GridBase::Ptr& grid) {
  openvdb::io::File file(path);
  file.write({grid});
  file.close();
}
}  // namespace

void writeLatticeVdbs(const std::string& dir) {
  openvdb::initialize();
  const double h = 0.05;
  writeGrid(dir + "/colour.vdb", linearGrid("c", openvdb::math::Transform::createLinearTransform(h)));
  auto shifted = openvdb::math::Transform::createLinearTransform(h);
  shifted->postTranslate(openvdb::Vec3d(0.5 * h));
  writeGrid(dir + "/colour_shifted.vdb", linearGrid("c", shifted));

  // A Gaussian blob at twice the voxel size, active where it exceeds 0.01.
  auto coarse = openvdb::FloatGrid::create(0.0f);
  coarse->setName("d");
  coarse->setTransform(openvdb::math::Transform::createLinearTransform(2.0 * h));
  {
    auto acc = coarse->getAccessor();
    for (int z = -12; z <= 12; ++z)
      for (int y = -12; y <= 12; ++y)
        for (int x = -12; x <= 12; ++x) {
          const openvdb::Vec3d p = coarse->transform().indexToWorld(openvdb::Coord(x, y, z)) -
                                   openvdb::Vec3d(0.1, -0.05, 0.0);
          const double v = std::exp(-p.lengthSqr() / (0.45 * 0.45));
          if (v > 0.01) acc.setValue(openvdb::Coord(x, y, z), float(v));
        }
  }
  writeGrid(dir + "/density_coarse.vdb", coarse);

  // The same field on the fine lattice: the coarse grid's trilinear interpolant at the fine
  // voxel centres. Fine cells nest in coarse ones, where that interpolant is trilinear, so
  // trilinear interpolation of these voxels is the coarse field again (up to float rounding).
  auto fine = openvdb::FloatGrid::create(0.0f);
  fine->setName("d");
  fine->setTransform(openvdb::math::Transform::createLinearTransform(h));
  {
    auto acc = fine->getAccessor();
    auto coarseAcc = coarse->getConstAccessor();
    for (int z = -26; z <= 26; ++z)
      for (int y = -26; y <= 26; ++y)
        for (int x = -26; x <= 26; ++x) {
          const double v = openvdb::tools::BoxSampler::sample(coarseAcc, openvdb::Vec3d(0.5 * x, 0.5 * y, 0.5 * z));
          if (v != 0.0) acc.setValue(openvdb::Coord(x, y, z), float(v));
        }
  }
  writeGrid(dir + "/density_fine.vdb", fine);
}

}  // namespace mfrt::testing
