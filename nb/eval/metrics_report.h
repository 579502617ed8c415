// Reporting of odometry metrics: the JSON fields of nb_eval and the human-readable table.
#pragma once
#include <ostream>
#include <string>
#include <vector>

#include "nb/eval/odometry_metrics.h"
#include "nb/io/json_writer.h"

namespace nb {

// Writes the fields of `m` into the currently open JSON object (t_err_pct, r_err_deg_per_100m,
// ate_m, rpe_trans_m, rpe_rot_deg, segments, scale, align, ...).
void write_metrics_json(JsonWriter& json, const OdometryMetrics& m);

// One table row per (name, metrics) pair, plus a mean row when there is more than one.
void print_metrics_table(std::ostream& os, const std::vector<std::pair<std::string, OdometryMetrics>>& rows);

}  // namespace nb
