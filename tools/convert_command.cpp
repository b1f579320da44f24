// `mfrt convert -o OUT.vdb NAME=FILE ...`: parses the command line into volume::ConvertInput
// and volume::ConvertOptions, runs volume::convertToVdb and prints one line per grid.
// Raw-file options (--dims, --type, ...) apply to every input that is not NIfTI.
#include "tools/convert_command.h"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "core/errors.h"
#include "core/memory_budget.h"
#include "volume/volume_convert.h"

namespace mfrt::tools {
namespace {

struct ConvertArgs {
  std::string output;
  std::vector<std::string> inputs;
  std::string dims, type, endian = "little", spacing, origin, units, gridClass = "unknown";
  std::uint64_t headerBytes = 0;
  double background = 0.0;
  bool forceFloat = false;
  bool quiet = false;
  std::string maxMemory;
};

/// Splits "a x b x c" / "a,b,c" (or a single value when `allowOne`) into three numbers.
template <typename T>
glm::vec<3, T, glm::defaultp> parseTriple(const std::string& text, const char* option, bool allowOne) {
  std::string s = text;
  for (char& c : s)
    if (c == 'x' || c == 'X' || c == ',') c = ' ';
  std::istringstream in(s);
  std::vector<T> v;
  T x;
  while (in >> x) v.push_back(x);
  const bool clean = in.eof();
  if (clean && v.size() == 3) return {v[0], v[1], v[2]};
  if (clean && allowOne && v.size() == 1) return {v[0], v[0], v[0]};
  throw SceneError(std::string("convert: ") + option + " '" + text + "': expected three " +
                   (std::is_integral<T>::value ? "integers" : "numbers") + " as AxBxC or A,B,C" +
                   (allowOne ? " (or one for all axes)" : ""));
}

volume::ConvertInput parseInput(const std::string& arg) {
  const std::size_t eq = arg.find('=');
  volume::ConvertInput in;
  if (eq == std::string::npos) {
    // No name given: the file name without folder and extension(s).
    std::string stem = arg.substr(arg.find_last_of('/') == std::string::npos ? 0 : arg.find_last_of('/') + 1);
    for (const char* ext : {".gz", ".nii", ".hdr", ".raw", ".nrrd", ".nhdr", ".mha", ".mhd", ".mgh", ".mgz", ".vti"})
      if (stem.size() > std::strlen(ext) && stem.compare(stem.size() - std::strlen(ext), std::string::npos, ext) == 0)
        stem.resize(stem.size() - std::strlen(ext));
    in.gridName = stem;
    in.path = arg;
  } else {
    in.gridName = arg.substr(0, eq);
    in.path = arg.substr(eq + 1);
    if (in.gridName.empty() || in.path.empty())
      throw SceneError("convert: input '" + arg + "': expected NAME=FILE");
  }
  return in;
}

void runConvert(const ConvertArgs& args, bool rawOptionGiven) {
  const auto start = std::chrono::steady_clock::now();
  if (!args.maxMemory.empty()) core::setMemoryLimit(core::parseByteSize(args.maxMemory, "--max-memory"));
  std::vector<volume::ConvertInput> inputs;
  for (const std::string& a : args.inputs) inputs.push_back(parseInput(a));

  volume::ConvertOptions options;
  options.background = args.background;
  options.forceFloat = args.forceFloat;
  options.gridClass = args.gridClass;
  const bool anyRaw = std::any_of(inputs.begin(), inputs.end(), [](const volume::ConvertInput& in) {
    return !volume::hasImageHeader(in.path);
  });
  if (anyRaw) {
    if (args.dims.empty() || args.type.empty())
      throw SceneError("convert: raw input needs --dims XxYxZ and --type (int8, uint8, int16, "
                       "uint16, int32, uint32, float32, float64)");
    options.hasRawLayout = true;
    options.raw.dims = parseTriple<int>(args.dims, "--dims", false);
    options.raw.type = volume::parseRawVoxelType(args.type);
    options.raw.bigEndian = args.endian == "big";
    if (!args.spacing.empty()) options.raw.spacing = parseTriple<double>(args.spacing, "--spacing", true);
    if (!args.origin.empty()) options.raw.origin = parseTriple<double>(args.origin, "--origin", false);
    options.raw.headerBytes = args.headerBytes;
    options.raw.units = args.units;
  } else if (rawOptionGiven) {
    throw SceneError("convert: --dims/--type/--endian/--spacing/--origin/--header-bytes/--units "
                     "describe raw files, but every input has a header (NIfTI, NRRD, MetaImage, MGH, "
                     "VTI) that gives them");
  }

  const std::vector<volume::ConvertedGrid> grids = volume::convertToVdb(inputs, args.output, options);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  for (const volume::ConvertedGrid& g : grids) {  // even with --quiet: the data changed
    for (const std::string& w : g.warnings)
      std::fprintf(stderr, "mfrt: warning: %s: %s\n", g.sourcePath.c_str(), w.c_str());
    if (g.nonFiniteVoxels > 0)  // one form for raw and NIfTI inputs
      std::fprintf(stderr, "mfrt: warning: %s (%s): %llu NaN/Inf voxel values (%llu NaN, %llu Inf, "
                   "%llu beyond the float range) written as the background %g\n", g.name.c_str(),
                   g.sourcePath.c_str(), (unsigned long long)g.nonFiniteVoxels,
                   (unsigned long long)g.nanVoxels, (unsigned long long)g.infVoxels,
                   (unsigned long long)g.beyondFloatVoxels, options.background);
  }
  if (args.quiet) return;
  for (const volume::ConvertedGrid& g : grids) {
    const double total = double(g.dims.x) * g.dims.y * g.dims.z;
    std::printf("%s <- %s (%s): %dx%dx%d, voxel %.4g x %.4g x %.4g (%s), %s, %llu active "
                "voxels (%.1f%%), values %g..%g\n",
                g.name.c_str(), g.sourcePath.c_str(), g.sourceFormat.c_str(), g.dims.x, g.dims.y,
                g.dims.z, g.spacing.x, g.spacing.y, g.spacing.z, g.transformSource.c_str(),
                g.valueType.c_str(), static_cast<unsigned long long>(g.activeVoxels),
                total > 0 ? 100.0 * double(g.activeVoxels) / total : 0.0, g.minValue, g.maxValue);
  }
  std::printf("wrote %s: %zu grid%s in %.2f s\n", args.output.c_str(), grids.size(),
              grids.size() == 1 ? "" : "s", seconds);
}

}  // namespace

void registerConvertCommand(CLI::App& app) {
  auto args = std::make_shared<ConvertArgs>();
  CLI::App* cmd = app.add_subcommand(
      "convert", "Convert NIfTI (.nii, .nii.gz), NRRD (.nrrd, .nhdr), MetaImage (.mha, .mhd), "
                 "FreeSurfer (.mgh, .mgz), VTK image data (.vti) or raw volumes into one multi-grid "
                 ".vdb (or NanoVDB .nvdb)");
  cmd->footer(
      "Inputs are NAME=FILE: the grid name in the output (FILE alone takes the file's stem). All "
      "inputs must share dimensions and index-to-world transform. NIfTI orientation: the sform "
      "if sform_code > 0, else the qform if qform_code > 0, else pixdim scaling. Integer voxels "
      "give int32 grids (float with --float), float voxels float grids; voxels equal to "
      "--background are inactive.\n"
      "Example: mfrt convert -o brain.vdb t1=mni_t1.nii.gz gm=mni_gm.nii.gz wm=mni_wm.nii.gz");
  cmd->add_option("-o,--output", args->output, "Output .vdb, or .nvdb for NanoVDB (written to a "
                                               "temporary file, renamed when complete)")->required();
  cmd->add_option("inputs", args->inputs, "NAME=FILE ... (.nii/.nii.gz/.hdr NIfTI, "
                                          ".nrrd/.nhdr, .mha/.mhd, .mgh/.mgz, .vti; anything else raw)")->required()->default_str("");
  auto* dims = cmd->add_option("--dims", args->dims, "Raw: voxels along x, y, z, as XxYxZ");
  auto* type = cmd->add_option("--type", args->type, "Raw: voxel type")
                   ->check(CLI::IsMember({"int8", "uint8", "int16", "uint16", "int32", "uint32",
                                          "float32", "float", "float64", "double"}));
  auto* endian = cmd->add_option("--endian", args->endian, "Raw: byte order")
                     ->check(CLI::IsMember({"little", "big"}));
  auto* spacing = cmd->add_option("--spacing", args->spacing,
                                  "Raw: voxel edge lengths SXxSYxSZ, or one for all (default 1)");
  auto* origin = cmd->add_option("--origin", args->origin,
                                 "Raw: world position of voxel (0,0,0), X,Y,Z (default 0)");
  auto* header = cmd->add_option("--header-bytes", args->headerBytes,
                                 "Raw: bytes to skip at the start of the file");
  auto* units = cmd->add_option("--units", args->units, "Raw: spatial units for the metadata, e.g. mm");
  cmd->add_option("--background", args->background,
                  "Voxels equal to this stay inactive (sparse); the grids' background");
  cmd->add_flag("--float", args->forceFloat, "Write integer inputs as float grids (default int32)");
  cmd->add_option("--class", args->gridClass, "OpenVDB grid class")
      ->check(CLI::IsMember({"unknown", "fog", "level_set", "staggered"}));
  cmd->add_flag("-q,--quiet", args->quiet, "Print nothing on success");
  cmd->add_option("--max-memory", args->maxMemory,
                  "Refuse inputs whose voxel data and grid need more than SIZE (e.g. 8G; default: "
                  "the memory available)");
  cmd->callback([args, dims, type, endian, spacing, origin, header, units] {
    const bool rawOptionGiven = dims->count() || type->count() || endian->count() ||
                                spacing->count() || origin->count() || header->count() ||
                                units->count();
    runConvert(*args, rawOptionGiven);
  });
}

}  // namespace mfrt::tools
