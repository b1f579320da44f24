// Validation of the slot bindings of a VolumeClassifier; see volume_classifier.h.
#include "volume/volume_classifier.h"

#include <mutex>
#include <stdexcept>
#include <string>
#include <utility>

#include "volume/volume.h"

namespace mfrt::volume {

struct VolumeClassifier::OpticsCache {
  std::mutex mutex;
  std::vector<std::pair<std::array<double, 3>, std::shared_ptr<const OpticsTable>>> tables;
};

const char* toString(ClassificationOrder order) {
  switch (order) {
    case ClassificationOrder::InterpolateThenClassify: return "interpolateThenClassify";
    case ClassificationOrder::ClassifyThenInterpolate: return "classifyThenInterpolate";
    case ClassificationOrder::Mixed: return "mixed";
  }
  return "?";
}

VolumeClassifier::VolumeClassifier(const Volume& volume,
                                   std::shared_ptr<const CascadedDecoder> decoder,
                                   std::array<int, CascadedDecoder::kSlotCount> slotField,
                                   ClassificationOrder order)
    : m_decoder(std::move(decoder)),
      m_slotField(slotField),
      m_order(order),
      m_opticsCache(std::make_shared<OpticsCache>()) {
  if (!m_decoder) throw std::invalid_argument("VolumeClassifier: no decoder");
  for (std::size_t i = 0; i < CascadedDecoder::kSlotCount; ++i) {
    const int f = m_slotField[i];
    const std::string slot = "VolumeClassifier: slot " + std::to_string(i);
    if (m_decoder->hasTable(i) != (f != kNoField))
      throw std::invalid_argument(slot + (f == kNoField ? " has a table but no field"
                                                        : " has a field but no table"));
    if (f == kNoField) continue;
    if (f < 0 || std::size_t(f) >= volume.fieldCount())
      throw std::invalid_argument(slot + ": field index " + std::to_string(f) + " out of range");
    const FieldInfo& info = volume.field(std::size_t(f));
    if (info.label) m_labelSlots |= 1u << i;
    if (info.interpolation == Interpolation::Nearest) m_nearestSlots |= 1u << i;
  }
}

std::shared_ptr<const VolumeClassifier::OpticsTable> VolumeClassifier::cachedOptics(
    const std::array<double, 3>& key, const std::function<OpticsTable()>& build) const {
  std::lock_guard<std::mutex> lock(m_opticsCache->mutex);  // once per integrator, not per sample
  for (const auto& [k, table] : m_opticsCache->tables)
    if (k == key) return table;
  auto table = std::make_shared<const OpticsTable>(build());
  m_opticsCache->tables.emplace_back(key, table);
  return table;
}

}  // namespace mfrt::volume
