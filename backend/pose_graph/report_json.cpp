#include "backend/pose_graph/report_json.h"

#include <nlohmann/json.hpp>

#include "nb/io/atomic_file.h"

namespace nb::posegraph {

nlohmann::ordered_json report_to_json(const OptimiserReport& r) {
  nlohmann::ordered_json rejected = nlohmann::ordered_json::array();
  for (const RejectedLoop& l : r.rejected_loops)
    rejected.push_back(nlohmann::ordered_json{{"edge", l.edge}, {"from", l.from}, {"to", l.to}, {"chi2", l.chi2}});
  return {{"nodes", r.nodes},
          {"edges", r.edges},
          {"projected_information", r.projected_information},
          {"init_chi2", r.init_chi2},
          {"initial_chi2", r.initial_chi2},
          {"init", initialisation_name(r.init)},
          {"left_out_at_start", r.left_out_at_start},
          {"final_chi2", r.final_chi2},
          {"iterations", r.iterations},
          {"solves", r.solves},
          {"time_s", r.time_s},
          {"termination", r.termination},
          {"rejected_loops", rejected}};
}

void write_report_json(const std::string& path, const OptimiserReport& report) {
  write_file_atomic(path, [&](std::ostream& os) { os << report_to_json(report).dump(2) << '\n'; });
}

}  // namespace nb::posegraph
