// The optimiser report as JSON (nb::JsonWriter), written atomically.
#pragma once
#include <string>

#include "backend/pose_graph/optimiser.h"

namespace nb::posegraph {

// Keys: nodes, edges, initial_chi2, final_chi2, iterations, time_s, termination, rejected_loops
// ([{edge, from, to, chi2}]), plus init_chi2 (before initialisation), projected_information, solves.
std::string report_to_json(const OptimiserReport& report);
void write_report_json(const std::string& path, const OptimiserReport& report);

}  // namespace nb::posegraph
