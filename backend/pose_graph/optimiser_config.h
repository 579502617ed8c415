// The back-end's options in one place: OptimiserOptions with its defaults (configs/posegraph.yaml
// documents the same values), the names of its choices, and its validated reading from YAML.
#pragma once
#include <string>

#include "backend/pose_graph/robust.h"

namespace nb {
class ConfigReader;
}

namespace nb::posegraph {

// odometry: the poses as given (chained odometry); chordal: Carlone et al.'s start, robust when the
// objective is (optimiser.cpp); automatic ("auto"): chordal for graphs with loops unless the poses as
// given fit better, else odometry. From odometry, graphs with large rotation errors stop in local minima.
enum class Initialisation { odometry, chordal, automatic };
enum class TrustRegion { levenberg_marquardt, dogleg };
Initialisation parse_initialisation(const std::string& name);  // "odometry", "chordal", "auto"
std::string initialisation_name(Initialisation init);
TrustRegion parse_trust_region(const std::string& name);  // "lm", "dogleg"

struct OptimiserOptions {
  Initialisation init = Initialisation::automatic;
  TrustRegion trust_region = TrustRegion::levenberg_marquardt;
  RobustKernel robust = RobustKernel::none;
  double robust_scale = 3.5;  // in units of |L^T e|; 3.5^2 ~ the 95% quantile of chi2 with 6 dof
  RobustOn robust_on = RobustOn::loops;
  bool anneal = true;  // graduated non-convexity on the robust scale (needs robust != none)
  double anneal_factor = 4.0;
  int anneal_stage_iterations = 5;  // Ceres iterations of each stage but the last
  // After optimising, the worst loop edges with e^T Omega e above reject_chi2 (99.9% of chi2 with
  // 6 dof) are switched off and the graph re-optimised; switched-off loops that fit again are
  // switched back on; up to reject_rounds re-solves, without the kernel. From the chordal start (and
  // auto) the loops 10x above reject_chi2 there start switched off and loops get no kernel at all: it
  // is not needed then, and it would stretch true loops past reject_chi2.
  bool reject_outlier_loops = false;
  double reject_chi2 = 22.46;
  int reject_rounds = 8;
  int max_iterations = 100;  // Ceres iterations per solve (each annealing stage is one solve)
  double function_tolerance = 1e-7;
  // How to run, not what to solve: set by the caller, not read from YAML.
  int threads = 1;
  bool verbose = false;  // Ceres progress to stdout
};

// Every key of configs/posegraph.yaml from the mapping `reader` is on (a whole file, or a section of a
// larger one); absent keys keep the defaults. Unknown keys, bad names and values out of range are
// nb::Error naming the file and key.
OptimiserOptions read_optimiser_options(ConfigReader reader);
// The same for a whole YAML file.
OptimiserOptions read_optimiser_options(const std::string& yaml_path);

}  // namespace nb::posegraph
