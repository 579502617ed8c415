// Trajectory metrics: KITTI odometry segment errors exactly as the devkit's evaluate_odometry.cpp,
// ATE/RPE as kitti-odom-eval, and evo-style APE / RPE over a path distance.
#pragma once
#include <string>
#include <vector>

#include "nb/geometry/se3.h"

namespace nb {

enum class Alignment { none, scale, six_dof, seven_dof };
Alignment parse_alignment(const std::string& name);  // "none", "scale", "6dof", "7dof"
std::string alignment_name(Alignment a);

struct SegmentError {
  size_t first_frame = 0;
  double length_m = 0;  // 100 .. 800
  double t_err = 0;     // |t_E| / length (fraction, not %)
  double r_err = 0;     // rotation angle of E / length (rad / m)
  double speed = 0;     // length / (frames * 0.1 s), as the devkit
};

struct OdometryMetrics {
  double t_err_pct = 0;           // mean over segments of t_err, in %
  double r_err_deg_per_100m = 0;  // mean over segments of r_err, in deg / 100 m
  double ate_m = 0;               // RMSE of positions after alignment
  double rpe_trans_m = 0;         // mean translation error between consecutive frames (m)
  double rpe_rot_deg = 0;         // mean rotation error between consecutive frames (deg)
  double scale = 1;               // scale applied by the alignment (1 for none / 6dof)
  Alignment align = Alignment::none;
  size_t frames = 0;  // frames evaluated
  std::vector<SegmentError> segments;
  // Per segment length (100..800): mean t_err (%) and r_err (deg/100 m), NaN where no segment exists.
  std::vector<double> t_err_by_length_pct, r_err_by_length_deg;
  // evo-style figures on the raw (not first-frame-relative) poses.
  double ape_trans_rmse_m = 0;  // APE after SE(3) Umeyama alignment (Sim(3) when align = 7dof)
  double rpe_delta_m = 0;       // path distance of the RPE pairs (0 = not computed)
  double rpe_delta_trans_rmse_m = 0, rpe_delta_rot_rmse_deg = 0;
  size_t rpe_delta_pairs = 0;
  // Matched positions after the first-frame change and the alignment (for plots).
  std::vector<Eigen::Vector3d> gt_positions, est_positions;
};

struct MetricOptions {
  // The path distance that decides which frame ends a segment is cumulated in float with none, as the
  // devkit does (its figures to the last digit), and in double with scale / 6dof / 7dof, as
  // kitti-odom-eval, whose alignment modes these are, does. The float sum drifts by millimetres
  // (4.5 mm over 00's 3.7 km), which ends a few segments one frame apart (2 on 00 and 06, 4 on 02 and
  // 08): 7dof t_err of a perturbed 06 is 3.38296 % in double, 3.38287 % in float.
  Alignment align = Alignment::none;
  int step_size = 10;  // first frames of segments, every 10 frames as the devkit
  std::vector<double> lengths = {100, 200, 300, 400, 500, 600, 700, 800};
  double rpe_delta_m = 0;  // > 0: also evo's RPE between poses this path distance apart
};

// gt: T_world_cam for every frame; est: poses for the frames est_frames (increasing indices into gt).
// As kitti-odom-eval: frames missing from est are skipped (a segment counts only if both ends are
// estimated); the path distances are those of the whole ground truth. Throws nb::Error if est is
// empty or names a frame beyond gt.
OdometryMetrics evaluate_odometry(const std::vector<Pose>& gt, const std::vector<Pose>& est,
                                  const std::vector<long>& est_frames, const MetricOptions& options = {});
// est[i] is frame i (a plain KITTI file, possibly shorter than gt).
OdometryMetrics evaluate_odometry(const std::vector<Pose>& gt, const std::vector<Pose>& est,
                                  const MetricOptions& options = {});

}  // namespace nb
