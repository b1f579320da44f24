// `mfrt study`: sweeps of scene settings against the continuum-limit reference, and the
// paper's section-5 cell table (--cell-table).
#pragma once

namespace CLI {
class App;
}

namespace mfrt::tools {

/// Adds the `study` subcommand to `app`; its callback runs the study and throws mfrt errors.
void registerStudyCommand(CLI::App& app);

}  // namespace mfrt::tools
