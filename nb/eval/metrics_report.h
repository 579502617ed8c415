// Reporting of odometry metrics: the JSON fields of nb_eval and nb_infer and the human-readable table.
#pragma once
#include <nlohmann/json_fwd.hpp>
#include <ostream>
#include <string>
#include <vector>

#include "nb/eval/odometry_metrics.h"

namespace nb {

// The fields of `m` as a JSON object, in this order: t_err_pct, r_err_deg_per_100m, ate_m, rpe_trans_m,
// rpe_rot_deg, segments, scale, align, ... (non-finite figures are dumped as null).
nlohmann::ordered_json metrics_json(const OdometryMetrics& m);

// One table row per (name, metrics) pair, plus a mean row when there is more than one.
void print_metrics_table(std::ostream& os, const std::vector<std::pair<std::string, OdometryMetrics>>& rows);

}  // namespace nb
