// `mfrt convert`: NIfTI and raw scanner volumes into one multi-grid .vdb. Only argument
// parsing lives here; the conversion is volume/volume_convert.h.
#pragma once

namespace CLI {
class App;
}

namespace mfrt::tools {

/// Adds the `convert` subcommand to `app`; its callback converts and throws mfrt errors.
void registerConvertCommand(CLI::App& app);

}  // namespace mfrt::tools
