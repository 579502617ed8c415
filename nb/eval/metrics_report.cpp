#include "nb/eval/metrics_report.h"

#include <cstdio>
#include <nlohmann/json.hpp>

namespace nb {

nlohmann::ordered_json metrics_json(const OdometryMetrics& m) {
  nlohmann::ordered_json j{{"t_err_pct", m.t_err_pct},
                           {"r_err_deg_per_100m", m.r_err_deg_per_100m},
                           {"ate_m", m.ate_m},
                           {"rpe_trans_m", m.rpe_trans_m},
                           {"rpe_rot_deg", m.rpe_rot_deg},
                           {"segments", m.segments.size()},
                           {"scale", m.scale},
                           {"align", alignment_name(m.align)},
                           {"frames", m.frames},
                           {"t_err_by_length_pct", m.t_err_by_length_pct},
                           {"r_err_by_length_deg_per_100m", m.r_err_by_length_deg},
                           {"ape_trans_rmse_m", m.ape_trans_rmse_m}};
  if (m.rpe_delta_m > 0) {
    j["rpe_delta_m"] = m.rpe_delta_m;
    j["rpe_delta_pairs"] = m.rpe_delta_pairs;
    j["rpe_delta_trans_rmse_m"] = m.rpe_delta_trans_rmse_m;
    j["rpe_delta_rot_rmse_deg"] = m.rpe_delta_rot_rmse_deg;
  }
  return j;
}

void print_metrics_table(std::ostream& os, const std::vector<std::pair<std::string, OdometryMetrics>>& rows) {
  char line[256];
  std::snprintf(line, sizeof(line), "%-8s %7s %10s %12s %9s %10s %10s %8s %7s %9s\n", "seq", "frames", "t_err(%)",
                "r_err(d/100m)", "ATE(m)", "RPE_t(m)", "RPE_r(deg)", "scale", "segs", "APE(m)");
  os << line;
  OdometryMetrics sum;
  for (const auto& [name, m] : rows) {
    std::snprintf(line, sizeof(line), "%-8s %7zu %10.2f %12.2f %9.2f %10.3f %10.3f %8.3f %7zu %9.2f\n", name.c_str(),
                  m.frames, m.t_err_pct, m.r_err_deg_per_100m, m.ate_m, m.rpe_trans_m, m.rpe_rot_deg, m.scale,
                  m.segments.size(), m.ape_trans_rmse_m);
    os << line;
    sum.t_err_pct += m.t_err_pct;
    sum.r_err_deg_per_100m += m.r_err_deg_per_100m;
    sum.ate_m += m.ate_m;
    sum.rpe_trans_m += m.rpe_trans_m;
    sum.rpe_rot_deg += m.rpe_rot_deg;
    sum.ape_trans_rmse_m += m.ape_trans_rmse_m;
  }
  if (rows.size() > 1) {
    const double n = static_cast<double>(rows.size());
    std::snprintf(line, sizeof(line), "%-8s %7s %10.2f %12.2f %9.2f %10.3f %10.3f %8s %7s %9.2f\n", "mean", "",
                  sum.t_err_pct / n, sum.r_err_deg_per_100m / n, sum.ate_m / n, sum.rpe_trans_m / n,
                  sum.rpe_rot_deg / n, "", "", sum.ape_trans_rmse_m / n);
    os << line;
  }
  if (!rows.empty() && rows.front().second.rpe_delta_m > 0) {
    os << "evo RPE over " << rows.front().second.rpe_delta_m << " m of path (RMSE):\n";
    for (const auto& [name, m] : rows) {
      std::snprintf(line, sizeof(line), "%-8s pairs %6zu  trans %9.3f m  rot %8.3f deg\n", name.c_str(),
                    m.rpe_delta_pairs, m.rpe_delta_trans_rmse_m, m.rpe_delta_rot_rmse_deg);
      os << line;
    }
  }
}

}  // namespace nb
