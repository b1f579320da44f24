// Reading the parts of the eq. (1) decoder from the scene file: a slot's lookup table L_i
// (control points, a full table or a label map; docs/decoder.md) and a per-channel operator
// (*10, *32, *(32)(10)). Apart from the volume loader, which reads fields and assembles the
// decoder from these parts. Errors name the file and the JSON pointer.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "scenes/json_reader.h"
#include "volume/channel_operator.h"
#include "volume/field.h"
#include "volume/lookup_table.h"

namespace mfrt::scenes {

/// A lookup table L_i: control points ("color"/"opacity" or "rgba"), a full table
/// ("entries") or a label map ("labels"); `field` gives the default "range" (its value range).
volume::LookupTable readTable(JsonReader r, const volume::FieldInfo& field);

/// An RgbaOperator at JSON pointer `p` of `where`'s file: "name" (all four channels),
/// [r, g, b, a] names, or {"ops": name or [4 names], "bits": w}.
volume::RgbaOperator readOperator(const nlohmann::json& v, const JsonReader& where, const std::string& p);

}  // namespace mfrt::scenes
