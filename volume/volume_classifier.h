// How a Volume's fields become rgba: the eq. (1) decoder, which field feeds each of its
// slots, and the classification order of sections 3 and 5. Kept apart from Volume (the
// voxels) and from the integrator (the ray), so one volume can be classified several ways
// and the decoder can be tested without grids. Validated once, at construction.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "core/optical_sample.h"

#include "volume/cascaded_decoder.h"

namespace mfrt::volume {

class Volume;

/// Order of interpolation and classification for every sample of a volume.
enum class ClassificationOrder {
  /// Interpolate each field with its own mode, then decode once (section 5: can show
  /// transfer-function artefacts such as the green boundary of the 0/100 example).
  InterpolateThenClassify,
  /// Decode each of the 8 neighbour voxels with its own field values, interpolate c a and a
  /// with the trilinear measure (Theorem 1, eq. 10), effective colour eq. (25). Per-field
  /// interpolation modes do not apply: every field is read at the voxels.
  ClassifyThenInterpolate,
  /// Label fields are classified at their voxels (per corner, eq. 10) while the other
  /// fields are reconstructed first (each in its own mode) and enter every corner's decode
  /// with their sample value; without label fields this is interpolate-then-classify.
  Mixed,
};

/// Scene-format name: "interpolateThenClassify", "classifyThenInterpolate", "mixed".
const char* toString(ClassificationOrder order);

/// Decoder + slot bindings + order. Immutable; share between threads.
class VolumeClassifier {
 public:
  static constexpr int kNoField = -1;
  /// slotField[i] = index of the Volume field read into decoder slot i, or kNoField; a slot
  /// has a field exactly when the decoder has a table there. Throws std::invalid_argument
  /// when a binding and the decoder disagree or an index is out of range for `volume`.
  VolumeClassifier(const Volume& volume, std::shared_ptr<const CascadedDecoder> decoder,
                   std::array<int, CascadedDecoder::kSlotCount> slotField,
                   ClassificationOrder order);

  const CascadedDecoder& decoder() const { return *m_decoder; }
  /// Field index feeding slot i, or kNoField.
  int slotField(std::size_t slot) const { return m_slotField[slot]; }
  ClassificationOrder order() const { return m_order; }
  /// Bit i set when slot i reads a label field (classified at voxels in the mixed order).
  std::uint32_t labelSlots() const { return m_labelSlots; }
  /// Bit i set when slot i reads a field in nearest mode.
  std::uint32_t nearestSlots() const { return m_nearestSlots; }

  /// Optics of every entry of a table, as an integrator's optical model makes them: per
  /// entry (the scalar kernels) and as float arrays (the packet kernel's gathers).
  struct OpticsTable {
    explicit OpticsTable(std::size_t n) : entries(n) {}
    std::vector<core::OpticalSample> entries;
    /// Per entry: extinction, red, green, blue as floats (filled by fillArrays()).
    std::vector<float> packed;
    /// Per entry: the straight opacity the optics came from (the lit packet kernel's eq. 14-15).
    std::vector<float> alphas;
    void fillArrays() {
      packed.resize(4 * entries.size());
      for (std::size_t k = 0; k < entries.size(); ++k) {
        packed[4 * k] = float(entries[k].extinction);
        packed[4 * k + 1] = entries[k].color.r;
        packed[4 * k + 2] = entries[k].color.g;
        packed[4 * k + 3] = entries[k].color.b;
      }
    }
  };
  /// The optics table for `key` (the integrator's optical model; opaque here), built by
  /// `build` on the first request and shared by every later one, so integrators made per
  /// tile do not each recompute it. Thread-safe; copies of a classifier share the cache.
  std::shared_ptr<const OpticsTable> cachedOptics(const std::array<double, 3>& key,
                                                  const std::function<OpticsTable()>& build) const;

 private:
  std::shared_ptr<const CascadedDecoder> m_decoder;
  std::array<int, CascadedDecoder::kSlotCount> m_slotField{};
  ClassificationOrder m_order;
  std::uint32_t m_labelSlots = 0, m_nearestSlots = 0;
  struct OpticsCache;
  std::shared_ptr<OpticsCache> m_opticsCache;
};

}  // namespace mfrt::volume
