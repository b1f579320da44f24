// Blackbody emission of a volume from one of its fields, a temperature (docs/scene-format.md,
// `volume.blackbody`): the production-VDB convention of a density grid that absorbs and a
// temperature grid that glows (Houdini, USD, pbrt-v4). Emission is proportional to
// absorption, pbrt-v4's sigma_a Le: a sample's effective colour gains Le(T) where its
// extinction is > 0, so a segment of transparency t adds Le (1 - t). Its own header so the
// scene model names it without the integrator.
#pragma once

#include <memory>

#include "core/blackbody.h"

namespace mfrt::volume {

/// Which field is the temperature and how its values become kelvin and radiance.
struct BlackbodyEmission {
  int temperatureField = -1;      ///< field index in the volume (sampled trilinearly)
  double temperatureScale = 1.0;  ///< kelvin = (value - temperatureOffset) * temperatureScale
  double temperatureOffset = 0.0;
  double emissionScale = 1.0;     ///< radiance scale (pbrt-v4's Lescale)
  /// scale * blackbodyRgb over the field's temperature range, built at load; immutable.
  std::shared_ptr<const core::BlackbodyTable> table;
};

}  // namespace mfrt::volume
