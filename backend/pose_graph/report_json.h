// The optimiser report as JSON (nlohmann), written atomically as a 2-space indented file.
#pragma once
#include <nlohmann/json_fwd.hpp>
#include <string>

#include "backend/pose_graph/optimiser.h"

namespace nb::posegraph {

// Keys: nodes, edges, projected_information, init_chi2 (before initialisation), initial_chi2, init (the
// start used, auto resolved), left_out_at_start, final_chi2, iterations, solves, time_s, termination,
// rejected_loops ([{edge, from, to, chi2}]).
nlohmann::ordered_json report_to_json(const OptimiserReport& report);
void write_report_json(const std::string& path, const OptimiserReport& report);

}  // namespace nb::posegraph
