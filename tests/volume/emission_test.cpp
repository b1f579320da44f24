// Blackbody emission (volume/emission.h) through the real integrator: a black absorbing box
// inside a larger box of constant temperature. Emission is proportional to absorption, so a
// ray through it gathers exactly Le(T) (1 - T_ray) whatever the quadrature (the colour is
// constant wherever the extinction is not zero); checked to 1e-5 of Le (the table's
// interpolation and float colour sums), with the temperature scale and offset applied, and
// nothing at all without emission or below 0 K.
#include <gtest/gtest.h>

#include "core/blackbody.h"
#include "core/front_to_back.h"
#include "volume/volume.h"
#include "volume/volume_classifier.h"
#include "volume/volume_integrator.h"

namespace mfrt::volume {
namespace {

FieldDesc box(const std::string& name, double half, double value) {
  FieldDesc d;
  d.name = name;
  ProceduralDesc p;
  p.kind = ProceduralDesc::Kind::Box;
  p.voxelSize = 0.05;
  p.lower = DVec3(-half);
  p.upper = DVec3(half);
  p.value = value;
  d.procedural = p;
  return d;
}

struct Traced {
  DVec3 color;
  double transparency;
};

Traced trace(const Volume& v, const VolumeClassifier& c, const BlackbodyEmission* e) {
  VolumeIntegrator integrator(v, c, OpticalModel{OpticalModel::Kind::Extinction, 1.0, 2.0});
  integrator.setEmission(e);
  integrator.setPacketKernel(false);  // T compared bit for bit with the (scalar) emission kernel
  core::Ray ray;
  ray.origin = DVec3(0.1, -0.05, -3.0);
  ray.direction = DVec3(0.0, 0.0, 1.0);
  core::MarchSettings settings;
  settings.step = 0.01;
  core::FrontToBack acc;
  core::RayCounters counters;
  integrator.integrate(ray, core::Interval{1.5, 4.5}, settings, acc, counters);
  return {acc.color(), acc.transparency()};
}

TEST(BlackbodyEmission, AbsorbingBoxGlowsWithPlancksColour) {
  VolumeBuilder b;
  b.add(box("density", 0.5, 1.0));
  b.add(box("temperature", 0.9, 3000.0));
  const auto v = b.build();
  CascadedDecoder::Tables t;
  t[0] = LookupTable::fromEntries(0.0, 1.0, {Vec4(0.0f), Vec4(0.0f, 0.0f, 0.0f, 0.5f)});  // black absorber
  const VolumeClassifier c(*v, std::make_shared<CascadedDecoder>(std::move(t)), {0, -1, -1, -1},
                           ClassificationOrder::InterpolateThenClassify);

  const Traced dark = trace(*v, c, nullptr);
  EXPECT_EQ(dark.color, DVec3(0.0));
  EXPECT_LT(dark.transparency, 0.5);  // about exp(-2 * 0.5 * 1)
  EXPECT_GT(dark.transparency, 0.2);

  const auto check = [&](double scale, double offset, double emissionScale, double kelvin) {
    BlackbodyEmission e;
    e.temperatureField = 1;
    e.temperatureScale = scale;
    e.temperatureOffset = offset;
    e.emissionScale = emissionScale;
    e.table = std::make_shared<core::BlackbodyTable>((3000.0 - offset) * scale, emissionScale);
    const Traced lit = trace(*v, c, &e);
    EXPECT_EQ(lit.transparency, dark.transparency);  // emission changes no extinction
    const DVec3 le = emissionScale * core::blackbodyRgb(kelvin);
    for (int a = 0; a < 3; ++a)
      EXPECT_NEAR(lit.color[a], le[a] * (1.0 - dark.transparency), 1e-5 * std::max(le.x, 1e-3))
          << "channel " << a << " at " << kelvin << " K";
  };
  check(1.0, 0.0, 1.0, 3000.0);
  check(0.5, 1000.0, 4.0, 1000.0);  // (3000 - 1000) * 0.5
  check(1.0, 0.0, 0.0, 3000.0);     // emissionScale 0: black

  BlackbodyEmission cold;  // offset beyond the field: T <= 0, no light
  cold.temperatureField = 1;
  cold.temperatureOffset = 4000.0;
  cold.table = std::make_shared<core::BlackbodyTable>(100.0, 1.0);
  EXPECT_EQ(trace(*v, c, &cold).color, DVec3(0.0));
}

}  // namespace
}  // namespace mfrt::volume
