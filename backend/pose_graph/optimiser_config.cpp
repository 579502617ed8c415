#include "backend/pose_graph/optimiser_config.h"

#include "nb/base/error.h"
#include "nb/config/config_reader.h"

namespace nb::posegraph {

Initialisation parse_initialisation(const std::string& name) {
  if (name == "odometry") return Initialisation::odometry;
  if (name == "chordal") return Initialisation::chordal;
  if (name == "auto") return Initialisation::automatic;
  fail("unknown initialisation '", name, "' (odometry, chordal, auto)");
}

std::string initialisation_name(Initialisation init) {
  switch (init) {
    case Initialisation::chordal:
      return "chordal";
    case Initialisation::automatic:
      return "auto";
    default:
      return "odometry";
  }
}

TrustRegion parse_trust_region(const std::string& name) {
  if (name == "lm") return TrustRegion::levenberg_marquardt;
  if (name == "dogleg") return TrustRegion::dogleg;
  fail("unknown trust region '", name, "' (lm, dogleg)");
}

namespace {

// A named choice: the parser's message (which lists the valid names) prefixed with the file and key.
template <typename Enum>
void get_choice(ConfigReader& r, const std::string& key, Enum& value, Enum (*parse)(const std::string&)) {
  std::string name;
  r.get(key, name);
  if (name.empty()) return;  // absent: the default
  try {
    value = parse(name);
  } catch (const Error& e) {
    r.error("'" + r.path_of(key) + "': " + e.what());
  }
}

}  // namespace

OptimiserOptions read_optimiser_options(ConfigReader r) {
  OptimiserOptions o;
  get_choice(r, "init", o.init, parse_initialisation);
  get_choice(r, "trust_region", o.trust_region, parse_trust_region);
  r.get("max_iterations", o.max_iterations, 1, 100000);
  r.get("function_tolerance", o.function_tolerance, 0.0, 1.0);
  get_choice(r, "robust", o.robust, parse_robust_kernel);
  r.get("robust_scale", o.robust_scale, 1e-9, 1e9);
  get_choice(r, "robust_on", o.robust_on, parse_robust_on);
  r.get("anneal", o.anneal);
  r.get("anneal_factor", o.anneal_factor, 1.01, 1e6);  // annealing_scales needs > 1
  r.get("anneal_stage_iterations", o.anneal_stage_iterations, 1, 100000);
  r.get("reject_outlier_loops", o.reject_outlier_loops);
  r.get("reject_chi2", o.reject_chi2, 1e-9, 1e12);
  r.get("reject_rounds", o.reject_rounds, 1, 1000);
  r.finish();
  return o;
}

OptimiserOptions read_optimiser_options(const std::string& yaml_path) {
  return read_optimiser_options(ConfigReader(load_yaml_file(yaml_path), yaml_path));
}

}  // namespace nb::posegraph
