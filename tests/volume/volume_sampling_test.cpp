// The real sampling path (VolumeIntegrator over OpenVDB grids): per-field nearest and
// trilinear reconstruction on a known ramp, the section-5 boundary example in both orders,
// the mixed order with a label field, and masked sub-fields of a real integer grid.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>

#include "tests/volume/grid_files.h"
#include "volume/volume.h"
#include "volume/volume_classifier.h"
#include "volume/volume_integrator.h"

namespace mfrt::volume {
namespace {
namespace fs = std::filesystem;
using LT = LookupTable;

class Sampling : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    s_path = (fs::temp_directory_path() /
              ("mfrt-sampling-" + std::to_string(::getpid()) + ".vdb"))
                 .string();
    testing::writeSamplingVdb(s_path);
    testing::writeMultiGridVdb(s_path + ".multi");
  }
  static void TearDownTestSuite() {
    fs::remove(s_path);
    fs::remove(s_path + ".multi");
  }
  static FieldDesc field(const std::string& name, const std::string& grid,
                         std::optional<Interpolation> interp = {}, bool label = false) {
    FieldDesc d;
    d.name = name;
    d.file = s_path;
    d.grid = grid;
    d.interpolation = interp;
    d.label = label;
    return d;
  }
  /// Table reading field values in [0, range] into red = v / range, opacity 1.
  static LT echo(double range, int entries) {
    std::vector<Vec4> e;
    for (int k = 0; k < entries; ++k) e.push_back(Vec4(float(k) / float(entries - 1), 0, 0, 1));
    return LT::fromEntries(0.0, range, e);
  }
  static std::string s_path;
};
std::string Sampling::s_path;

ClassifiedSample classify(const Volume& v, CascadedDecoder::Tables tables, std::array<int, 4> slots,
                          ClassificationOrder order, const DVec3& p,
                          RgbaOperator op10 = RgbaOperator::allOr()) {
  const VolumeClassifier c(v, std::make_shared<CascadedDecoder>(std::move(tables), RgbaOperator::allOr(), op10),
                           slots, order);
  VolumeIntegrator integrator(v, c, OpticalModel{});
  return integrator.classifyAt(p);
}

TEST_F(Sampling, NearestAndTrilinearOnARamp) {
  VolumeBuilder b;
  b.add(field("lin", "ramp", Interpolation::Trilinear));
  b.add(field("near", "ramp", Interpolation::Nearest));
  const auto v = b.build();
  for (double x : {1.0, 1.25, 1.5, 1.75, 2.4}) {
    CascadedDecoder::Tables t;
    t[0] = echo(30.0, 301);
    const DVec3 p(x, 0.3, 0.6);
    const ClassifiedSample lin = classify(*v, t, {0, -1, -1, -1}, ClassificationOrder::InterpolateThenClassify, p);
    EXPECT_NEAR(lin.color.r, 10.0 * x / 30.0, 0.5 / 300.0 + 1e-6) << x;
    const ClassifiedSample near = classify(*v, t, {1, -1, -1, -1}, ClassificationOrder::InterpolateThenClassify, p);
    // Nearest voxel centre; a tie (x = 1.5) goes to the lower one.
    const double nearest = x - std::floor(x) > 0.5 ? std::ceil(x) : std::floor(x);
    EXPECT_NEAR(near.color.r, 10.0 * nearest / 30.0, 1e-6) << x;
  }
  // The single-field fast path and the general path agree.
  CascadedDecoder::Tables t;
  t[0] = echo(30.0, 301);
  const VolumeClassifier fast(*v, std::make_shared<CascadedDecoder>(t), {0, -1, -1, -1},
                              ClassificationOrder::InterpolateThenClassify);
  VolumeIntegrator fi(*v, fast, OpticalModel{});
  EXPECT_TRUE(fi.usesSingleFieldPath());
  const VolumeClassifier general(*v, std::make_shared<CascadedDecoder>(t), {0, -1, -1, -1},
                                 ClassificationOrder::ClassifyThenInterpolate);
  VolumeIntegrator gi(*v, general, OpticalModel{});
  EXPECT_FALSE(gi.usesSingleFieldPath());
  for (double x : {0.3, 1.6, 2.9})
    EXPECT_NEAR(fi.classifyAt(DVec3(x, 0.2, 0.7)).color.r, gi.classifyAt(DVec3(x, 0.2, 0.7)).color.r, 1.0 / 300.0);
}

TEST_F(Sampling, SectionFiveBoundaryPaleRedVersusGreen) {
  // L(0) = (0,0,0,0), L(50) = (0,1,0,1), L(100) = (1,0,0,1); voxels 0 and 100.
  VolumeBuilder b;
  b.add(field("edge", "edge"));
  const auto v = b.build();
  CascadedDecoder::Tables t;
  t[0] = LT::fromEntries(0.0, 100.0, {Vec4(0, 0, 0, 0), Vec4(0, 1, 0, 1), Vec4(1, 0, 0, 1)});
  const DVec3 mid(0.5, 0.0, 0.0);
  const ClassifiedSample cti = classify(*v, t, {0, -1, -1, -1}, ClassificationOrder::ClassifyThenInterpolate, mid);
  EXPECT_NEAR(cti.premultiplied.r, 0.5, 1e-6);  // pale red: half-opaque red
  EXPECT_NEAR(cti.premultiplied.g, 0.0, 1e-9);
  EXPECT_NEAR(cti.alpha, 0.5, 1e-6);
  EXPECT_NEAR(cti.color.r, 1.0, 1e-6);  // eq. (25): effective colour pure red
  EXPECT_NEAR(cti.color.g, 0.0, 1e-9);
  const ClassifiedSample itc = classify(*v, t, {0, -1, -1, -1}, ClassificationOrder::InterpolateThenClassify, mid);
  EXPECT_EQ(itc.color, DVec3(0, 1, 0));  // green artefact
  EXPECT_DOUBLE_EQ(itc.alpha, 1.0);
  // The optical sample carries eq. (25) colour and the opacity per unit as extinction.
  const VolumeClassifier c(*v, std::make_shared<CascadedDecoder>(t), {0, -1, -1, -1},
                           ClassificationOrder::ClassifyThenInterpolate);
  VolumeIntegrator integrator(*v, c, OpticalModel{OpticalModel::Kind::Opacity, 2.0, 1.0});
  const core::OpticalSample s = integrator.sampleAt(mid);
  EXPECT_NEAR(s.color.r, 1.0f, 1e-6f);
  EXPECT_NEAR(s.extinction, -std::log(0.5) / 2.0, 1e-6);
}

TEST_F(Sampling, MixedClassifiesLabelsAtTheirVoxels) {
  // F1 = label (1 at x = 0, 2 at x = 1), F0 = intensity (0 and 100); *10 = multiply.
  VolumeBuilder b;
  b.add(field("intensity", "edge"));
  b.add(field("label", "label", {}, true));
  const auto v = b.build();
  EXPECT_EQ(v->field(1).interpolation, Interpolation::Nearest);
  CascadedDecoder::Tables t;
  t[0] = LT::fromEntries(0.0, 100.0, {Vec4(1, 1, 1, 0.2f), Vec4(1, 1, 1, 1), Vec4(1, 1, 1, 0.6f)});
  t[1] = LT::fromLabels({{1, Vec4(1, 0, 0, 1)}, {2, Vec4(0, 0, 1, 1)}});
  const RgbaOperator mul = RgbaOperator::uniform(ChannelOp::Multiply);
  const DVec3 mid(0.5, 0.0, 0.0);
  // Mixed: each voxel's label with the interpolated intensity 50 -> (1,0,0,1), (0,0,1,1).
  const ClassifiedSample mixed = classify(*v, t, {0, 1, -1, -1}, ClassificationOrder::Mixed, mid, mul);
  EXPECT_NEAR(mixed.color.r, 0.5, 1e-6);
  EXPECT_NEAR(mixed.color.b, 0.5, 1e-6);
  EXPECT_NEAR(mixed.alpha, 1.0, 1e-6);
  // Interpolate-then-classify: the label is nearest (tie: voxel 0), intensity 50.
  const ClassifiedSample itc = classify(*v, t, {0, 1, -1, -1}, ClassificationOrder::InterpolateThenClassify, mid, mul);
  EXPECT_EQ(itc.color, DVec3(1, 0, 0));
  EXPECT_DOUBLE_EQ(itc.alpha, 1.0);
  // Classify-then-interpolate: (1,0,0,0.2) and (0,0,1,0.6) averaged by eq. (10).
  const ClassifiedSample cti = classify(*v, t, {0, 1, -1, -1}, ClassificationOrder::ClassifyThenInterpolate, mid, mul);
  EXPECT_NEAR(cti.alpha, 0.4, 1e-6);
  EXPECT_NEAR(cti.color.r, 0.25, 1e-6);
  EXPECT_NEAR(cti.color.b, 0.75, 1e-6);
}

TEST_F(Sampling, MaskedSubFieldsThroughARealIntegerGrid) {
  // 0xABCD: luminance-alpha style overlapping fields decoded by the *OR cascade.
  VolumeBuilder b;
  FieldDesc hi;
  hi.name = "hi";
  hi.file = s_path + ".multi";
  hi.grid = "packed";
  hi.mask = makeMaskedField(0xFF00, 8);
  FieldDesc mid = hi;
  mid.name = "mid";
  mid.mask = makeMaskedField(0x0FF0, 4);
  b.add(hi);
  b.add(mid);
  const auto v = b.build();
  CascadedDecoder::Tables t;
  std::vector<Vec4> lum, alpha;
  for (int k = 0; k < 256; ++k) {
    lum.push_back(Vec4(float(k) / 255.0f, 0, 0, 0));
    alpha.push_back(Vec4(0, 0, 0, float(k) / 255.0f));
  }
  t[1] = LT::fromEntries(0.0, 255.0, lum);
  t[0] = LT::fromEntries(0.0, 255.0, alpha);
  for (ClassificationOrder o : {ClassificationOrder::InterpolateThenClassify, ClassificationOrder::ClassifyThenInterpolate}) {
    const ClassifiedSample s = classify(*v, t, {1, 0, -1, -1}, o, DVec3(0.7, 0.8, 0.6));
    EXPECT_NEAR(s.color.r, 0xAB / 255.0, 1e-6);
    EXPECT_NEAR(s.alpha, 0xBC / 255.0, 1e-6);
  }
}

TEST_F(Sampling, ClassifierRejectsMismatchedBindings) {
  VolumeBuilder b;
  b.add(field("edge", "edge"));
  const auto v = b.build();
  CascadedDecoder::Tables t;
  t[0] = echo(1.0, 2);
  const auto dec = std::make_shared<CascadedDecoder>(t);
  EXPECT_THROW(VolumeClassifier(*v, dec, {-1, -1, -1, -1}, ClassificationOrder::Mixed), std::invalid_argument);
  EXPECT_THROW(VolumeClassifier(*v, dec, {0, 0, -1, -1}, ClassificationOrder::Mixed), std::invalid_argument);
  EXPECT_THROW(VolumeClassifier(*v, dec, {3, -1, -1, -1}, ClassificationOrder::Mixed), std::invalid_argument);
}

}  // namespace
}  // namespace mfrt::volume
