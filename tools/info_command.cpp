// `mfrt info`: prints volume::formatVdbInfo for each file named on the command line.
#include "tools/info_command.h"

#include <CLI/CLI.hpp>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "volume/volume_info.h"

namespace mfrt::tools {

void registerInfoCommand(CLI::App& app) {
  auto files = std::make_shared<std::vector<std::string>>();
  CLI::App* cmd = app.add_subcommand(
      "info", "List the grids of .vdb files: index, name, type, class, active voxels, index and "
              "world bounds, voxel size, value range, metadata");
  cmd->add_option("files", *files, "One or more .vdb (OpenVDB) or .nvdb (NanoVDB) files")->required()->default_str("");
  cmd->callback([files] {
    for (std::size_t i = 0; i < files->size(); ++i) {
      const std::string text =
          volume::formatVdbInfo((*files)[i], volume::readVdbInfo((*files)[i]));
      std::printf("%s%s", i ? "\n" : "", text.c_str());
    }
  });
}

}  // namespace mfrt::tools
