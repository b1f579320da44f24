// The effects a volume sampling kernel is compiled with (ARCHITECTURE.md, "Effects on
// demand"). The integrator picks one instantiation per interval from per-frame constants
// (lighting bound or not, shadow queries or not, subdivision depth > 0 or not), so the
// sample loop holds no test for an effect the scene does not use: the unlit kernel has no
// gradient or light code, the fixed-step kernel no refinement test.
//
// `AllCompiledIn` is the counterfactual kernel with every effect compiled in and each one
// switched by a run-time flag: it exists to measure what an unused effect would cost if
// effects were run-time ifs (tools: `--set integrator.kernel=all-effects`), and gives the
// same image bit for bit.
#pragma once

#include <string>

namespace mfrt::volume {

/// Run-time description of the kernel chosen for an interval (and reported in statistics).
struct KernelFeatures {
  bool lit = false;       ///< normal-weighted modulation (eq. 14-15): gradients, lights
  bool shadowed = false;  ///< lit and each light's visibility queried (shadow rays or field)
  bool adaptive = false;  ///< section 5 subdivision (maxSubdivisionDepth > 0)
  bool allCompiledIn = false;  ///< the every-effect kernel, effects switched at run time
  /// The packet kernel (volume/packet_march.h) marches these intervals: its instruction set
  /// and lanes, e.g. "AVX3x16"; empty for the scalar kernels.
  std::string packet;

  /// E.g. "lit+shadowed+adaptive", "unlit+fixed", "unlit+fixed+packet(AVX3x16)",
  /// "all-effects(unlit+fixed)".
  std::string name() const {
    std::string n = lit ? (shadowed ? "lit+shadowed" : "lit") : "unlit";
    n += adaptive ? "+adaptive" : "+fixed";
    if (!packet.empty()) n += "+packet(" + packet + ")";
    return allCompiledIn ? "all-effects(" + n + ")" : n;
  }
};

/// Compile-time feature set of one kernel instantiation. With `Runtime`, the effects are
/// compiled in and their KernelFeatures flags decide per sample.
template <bool Lit, bool Shadowed, bool Adaptive, bool Runtime = false>
struct FeatureSet {
  static constexpr bool lit = Lit;
  static constexpr bool shadowed = Shadowed;
  static constexpr bool adaptive = Adaptive;
  static constexpr bool runtime = Runtime;
};

using AllEffectsCompiledIn = FeatureSet<true, true, true, true>;

/// Calls `body(FeatureSet<...>{})` for the instantiation matching `f`: one switch per call,
/// outside any sample loop. Shadowed without lit does not exist (only lit samples query
/// lights), so there are six specialised kernels plus the every-effect one.
template <class Body>
decltype(auto) dispatchKernel(const KernelFeatures& f, Body&& body) {
  if (f.allCompiledIn) return body(AllEffectsCompiledIn{});
  if (!f.lit)
    return f.adaptive ? body(FeatureSet<false, false, true>{}) : body(FeatureSet<false, false, false>{});
  if (!f.shadowed)
    return f.adaptive ? body(FeatureSet<true, false, true>{}) : body(FeatureSet<true, false, false>{});
  return f.adaptive ? body(FeatureSet<true, true, true>{}) : body(FeatureSet<true, true, false>{});
}

}  // namespace mfrt::volume
