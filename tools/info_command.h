// `mfrt info FILE.vdb`: lists the grids of a .vdb file. The summary itself is
// volume/volume_info.h; this file only wires it to the command line.
#pragma once

namespace CLI {
class App;
}

namespace mfrt::tools {

/// Adds the `info` subcommand to `app`; its callback prints the summary and throws mfrt errors.
void registerInfoCommand(CLI::App& app);

}  // namespace mfrt::tools
