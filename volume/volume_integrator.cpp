// The hot loop's volume side: OpenVDB trilinear sampling in index space, classification
// through the lookup table, conversion to extinction. The ray is mapped into index
// space once per interval (the transform is affine), so a sample costs one accessor
// lookup, one table lookup and no transform.
#include "volume/volume_integrator.h"

#include <openvdb/tools/Interpolation.h>

#include "core/optical_sample.h"
#include "volume/lookup_table.h"
#include "volume/volume_grid_impl.h"

namespace mfrt::volume {

struct VolumeIntegrator::Impl {
  Impl(const VolumeGrid& g, const LookupTable& t, const OpticalModel& m)
      : grid(*g.impl().grid), accessor(grid.getConstAccessor()), table(t), model(m) {}

  /// Index-space position of world point origin + t * direction, set per ray.
  void setRay(const core::Ray& ray) {
    const openvdb::math::Transform& xform = grid.transform();
    const openvdb::Vec3d o(ray.origin.x, ray.origin.y, ray.origin.z);
    const openvdb::Vec3d d(ray.direction.x, ray.direction.y, ray.direction.z);
    indexOrigin = xform.worldToIndex(o);
    indexDirection = xform.worldToIndex(o + d) - indexOrigin;  // affine: exact map of d
  }

  core::OpticalSample classify(float value) const {
    const Vec4 rgba = table.lookup(value);
    core::OpticalSample s;
    s.color = Vec3(rgba);
    s.extinction = model.kind == OpticalModel::Kind::Opacity
                       ? core::extinctionFromOpacity(rgba.a, model.opacityUnit)
                       : double(rgba.a) * model.extinctionScale;
    return s;
  }

  core::OpticalSample sampleIndex(const openvdb::Vec3d& p) {
    return classify(openvdb::tools::BoxSampler::sample(accessor, p));
  }

  core::OpticalSample sampleRay(double t) { return sampleIndex(indexOrigin + t * indexDirection); }

  const openvdb::FloatGrid& grid;
  openvdb::FloatGrid::ConstAccessor accessor;
  const LookupTable& table;
  OpticalModel model;
  openvdb::Vec3d indexOrigin, indexDirection;
};

VolumeIntegrator::VolumeIntegrator(const VolumeGrid& grid, const LookupTable& table,
                                   const OpticalModel& model)
    : m_impl(std::make_unique<Impl>(grid, table, model)) {}

VolumeIntegrator::~VolumeIntegrator() = default;

void VolumeIntegrator::integrate(const core::Ray& ray, const core::Interval& interval,
                                 const core::MarchSettings& settings, core::FrontToBack& acc,
                                 core::RayCounters& counters) {
  Impl& impl = *m_impl;
  impl.setRay(ray);
  core::march(interval, settings, [&impl](double t) { return impl.sampleRay(t); }, acc,
              counters);
}

core::OpticalSample VolumeIntegrator::sampleAt(const DVec3& p) {
  const openvdb::Vec3d w(p.x, p.y, p.z);
  return m_impl->sampleIndex(m_impl->grid.transform().worldToIndex(w));
}

core::ContinuumResult VolumeIntegrator::integrateReference(const core::Ray& ray,
                                                           const core::Interval& interval,
                                                           double initialStep, double tolerance) {
  Impl& impl = *m_impl;
  impl.setRay(ray);
  return core::integrateContinuum(
      interval, [&impl](double t) { return impl.sampleRay(t); }, initialStep, tolerance);
}

}  // namespace mfrt::volume
