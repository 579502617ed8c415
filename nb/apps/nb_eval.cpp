// nb_eval: KITTI odometry metrics (devkit segment errors, ATE, RPE, evo-style APE/RPE) for one
// trajectory or a batch of sequences, with a table on stdout, JSON and PNG plots.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <tuple>

#include "nb/app/app.h"
#include "nb/base/error.h"
#include "nb/eval/eval_plots.h"
#include "nb/eval/metrics_report.h"
#include "nb/io/atomic_file.h"
#include "nb/io/path_checks.h"
#include "nb/io/pose_io.h"

namespace fs = std::filesystem;

namespace {

struct Options {
  std::string gt, est, gt_dir, est_dir, seqs, json, plot_dir, align = "none", format = "auto";
  double rpe_delta_m = 0;
};

// Every figure must be a number; the one exception is the segment errors of a trajectory too short for
// any segment, which are undefined (NaN, written as null) rather than wrong.
void require_finite(const nb::OdometryMetrics& m, const std::string& what) {
  const bool undefined_segments = m.segments.empty();
  const std::tuple<const char*, double, bool> figures[] = {
      {"t_err_pct", m.t_err_pct, undefined_segments},
      {"r_err_deg_per_100m", m.r_err_deg_per_100m, undefined_segments},
      {"ate_m", m.ate_m, false},
      {"rpe_trans_m", m.rpe_trans_m, false},
      {"rpe_rot_deg", m.rpe_rot_deg, false},
      {"scale", m.scale, false},
      {"ape_trans_rmse_m", m.ape_trans_rmse_m, false},
      {"rpe_delta_trans_rmse_m", m.rpe_delta_trans_rmse_m, false},
      {"rpe_delta_rot_rmse_deg", m.rpe_delta_rot_rmse_deg, false}};
  for (const auto& [name, v, may_be_undefined] : figures)
    if (!std::isfinite(v) && !(may_be_undefined && std::isnan(v)))
      nb::fail(what, ": ", name, " came out ", v,
               " (a degenerate trajectory, e.g. one that never moves, under --align ", nb::alignment_name(m.align),
               "); nothing written");
}

nb::OdometryMetrics evaluate_files(const std::string& gt_path, const std::string& est_path, const Options& o) {
  const nb::Trajectory gt = nb::read_trajectory(gt_path, nb::PoseFormat::kitti);
  const nb::Trajectory est = nb::read_trajectory(est_path, nb::parse_pose_format(o.format));
  if (est.size() == 0) nb::fail(est_path, ": no poses");
  nb::MetricOptions mo;
  mo.align = nb::parse_alignment(o.align);
  mo.rpe_delta_m = o.rpe_delta_m;
  nb::OdometryMetrics m;
  try {
    m = nb::evaluate_odometry(gt.poses, est.poses, est.frames, mo);
  } catch (const nb::Error& e) {
    nb::fail(est_path, " vs ", gt_path, ": ", e.what());
  }
  require_finite(m, est_path + " vs " + gt_path);
  return m;
}

std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}

// One evaluation: the row name, the ground truth and the estimate.
struct Job {
  std::string name, gt, est;
};

std::vector<Job> jobs(const Options& o) {
  if (!o.gt.empty()) {
    if (o.est.empty()) nb::fail("--gt needs --est");
    return {{fs::path(o.est).stem().string(), o.gt, o.est}};
  }
  if (o.gt_dir.empty() || o.est_dir.empty()) nb::fail("give --gt and --est, or --gt-dir and --est-dir");
  for (const auto& [flag, dir] : {std::pair{"--gt-dir", o.gt_dir}, std::pair{"--est-dir", o.est_dir}})
    if (!fs::is_directory(dir)) nb::fail(flag, " ", dir, ": not a folder");
  std::vector<std::string> seqs = split_list(o.seqs);
  if (seqs.empty()) {  // every estimate that has a ground truth
    for (const auto& entry : fs::directory_iterator(o.est_dir))
      if (entry.path().extension() == ".txt" && fs::exists(fs::path(o.gt_dir) / entry.path().filename()))
        seqs.push_back(entry.path().stem().string());
    std::sort(seqs.begin(), seqs.end());
    if (seqs.empty()) nb::fail("no estimate in ", o.est_dir, " has a ground truth file in ", o.gt_dir);
  }
  std::vector<Job> out;
  for (const std::string& seq : seqs) {
    const std::string gt = (fs::path(o.gt_dir) / (seq + ".txt")).string();
    const std::string est = (fs::path(o.est_dir) / (seq + ".txt")).string();
    for (const auto& p : {gt, est})
      if (!fs::exists(p)) nb::fail("sequence ", seq, ": file not found: ", p);
    out.push_back({seq, gt, est});
  }
  return out;
}

std::string plot_path(const Options& o, const std::string& name, const char* kind) {
  return (fs::path(o.plot_dir) / (name + kind)).string();
}

int run(const Options& o) {
  const std::vector<Job> todo = jobs(o);
  std::vector<nb::NamedPath> inputs, outputs{{"--json", o.json}};
  for (const Job& j : todo) {
    inputs.push_back({o.gt.empty() ? "ground truth" : "--gt", j.gt});
    inputs.push_back({o.est.empty() ? "estimate" : "--est", j.est});
    if (!o.plot_dir.empty())
      for (const char* kind : {"_top.png", "_errors.png"}) outputs.push_back({"--plot", plot_path(o, j.name, kind)});
  }
  nb::check_outputs(inputs, outputs);
  std::vector<std::pair<std::string, nb::OdometryMetrics>> rows;
  for (const Job& j : todo) rows.emplace_back(j.name, evaluate_files(j.gt, j.est, o));
  nb::print_metrics_table(std::cout, rows);

  if (!o.plot_dir.empty()) {
    for (const auto& [name, m] : rows) {
      nb::plot_top_view(plot_path(o, name, "_top.png"), m, "sequence " + name);
      nb::plot_segment_errors(plot_path(o, name, "_errors.png"), m, "sequence " + name);
    }
    std::cout << "plots written to " << o.plot_dir << "\n";
  }
  if (!o.json.empty()) {
    nb::write_file_atomic(o.json, [&](std::ostream& os) {
      nlohmann::ordered_json json;
      if (rows.size() == 1 && !o.gt.empty()) {
        json = nb::metrics_json(rows.front().second);
      } else {
        // Top-level figures are the means over sequences, as papers report them; the segment errors over
        // the sequences that have segments (undefined, null, when none has).
        nb::OdometryMetrics mean;
        mean.align = rows.front().second.align;
        mean.scale = 0;
        const double with_segments = static_cast<double>(
            std::count_if(rows.begin(), rows.end(), [](const auto& row) { return !row.second.segments.empty(); }));
        for (const auto& [name, m] : rows) {
          const double n = static_cast<double>(rows.size());
          if (!m.segments.empty()) {
            mean.t_err_pct += m.t_err_pct / with_segments;
            mean.r_err_deg_per_100m += m.r_err_deg_per_100m / with_segments;
          }
          mean.ate_m += m.ate_m / n;
          mean.rpe_trans_m += m.rpe_trans_m / n;
          mean.rpe_rot_deg += m.rpe_rot_deg / n;
          mean.scale += m.scale / n;
          mean.ape_trans_rmse_m += m.ape_trans_rmse_m / n;
          mean.frames += m.frames;
          mean.segments.insert(mean.segments.end(), m.segments.begin(), m.segments.end());
        }
        if (with_segments == 0) mean.t_err_pct = mean.r_err_deg_per_100m = std::nan("");
        json = nb::metrics_json(mean);
        for (const auto& [name, m] : rows) json["sequences"][name] = nb::metrics_json(m);
      }
      // A sequence name that is not UTF-8 (a file name) must not stop the report.
      os << json.dump(2, ' ', false, nlohmann::ordered_json::error_handler_t::replace) << '\n';
    });
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App cli{"KITTI odometry evaluation: devkit segment errors (t_err %, r_err deg/100 m), ATE, RPE, evo APE",
               "nb_eval"};
  Options o;
  cli.add_option("--gt", o.gt, "Ground-truth poses (KITTI, 12 columns)");
  cli.add_option("--est", o.est, "Estimated poses (KITTI 12 or 13 columns, or TUM)");
  cli.add_option("--gt-dir", o.gt_dir, "Batch: folder of ground-truth XX.txt");
  cli.add_option("--est-dir", o.est_dir, "Batch: folder of estimated XX.txt");
  cli.add_option("--seqs", o.seqs, "Batch: comma-separated sequences (default: all estimates with ground truth)");
  cli.add_option("--align", o.align, "none | scale | 6dof | 7dof")
      ->check(CLI::IsMember({"none", "scale", "6dof", "7dof"}));
  cli.add_option("--format", o.format, "Estimate format: auto | kitti | kitti13 | tum")
      ->check(CLI::IsMember({"auto", "kitti", "kitti13", "tum"}));
  cli.add_option("--rpe-delta-m", o.rpe_delta_m, "Also evo's RPE between poses this path distance apart (m)")
      ->check(CLI::NonNegativeNumber);
  cli.add_option("--json", o.json, "Write the metrics as JSON");
  cli.add_option("--plot", o.plot_dir, "Write PNG plots (top view, errors vs segment length) to this folder");
  return nb::run_app(cli, argc, argv, [&] { return run(o); });
}
