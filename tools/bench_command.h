// `mfrt bench`: renders a scene several times and prints the median and spread of each
// phase, so frame times are quoted from repeated runs, not one.
#pragma once

namespace CLI {
class App;
}

namespace mfrt::tools {

/// Adds the `bench` subcommand to `app`.
void registerBenchCommand(CLI::App& app);

}  // namespace mfrt::tools
