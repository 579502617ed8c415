#include "nb/eval/odometry_metrics.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "nb/base/error.h"

namespace nb {
namespace {

// General 4x4 inverse, as the devkit (Matrix::inv) and kitti-odom-eval (np.linalg.inv) use: KITTI's
// stored rotations are orthonormal only to ~1e-7, and a transpose-inverse would turn that into a
// spurious rotation error (0.04 deg/100 m for ground truth against itself on 00).
Pose inv(const Pose& T) {
  Pose out;
  out.matrix() = T.matrix().inverse();
  return out;
}

// The devkit's rotationError: acos of the clamped trace, without re-orthonormalisation.
double rotation_error(const Pose& E) {
  const double d = 0.5 * (E.linear()(0, 0) + E.linear()(1, 1) + E.linear()(2, 2) - 1.0);
  return std::acos(std::max(std::min(d, 1.0), -1.0));
}

// Cumulative path distances along `poses` (the devkit's trajectoryDistances) in Real: float for the
// devkit, double for kitti-odom-eval (see MetricOptions). They decide which frame ends a segment.
template <typename Real>
std::vector<Real> trajectory_distances(const std::vector<Pose>& poses) {
  std::vector<Real> dist(poses.size(), Real(0));
  for (size_t i = 1; i < poses.size(); ++i) {
    const Eigen::Vector3d d = poses[i - 1].translation() - poses[i].translation();
    dist[i] = dist[i - 1] + static_cast<Real>(d.norm());
  }
  return dist;
}

template <typename Real>
long last_frame_from_segment_length(const std::vector<Real>& dist, size_t first, Real len) {
  for (size_t i = first; i < dist.size(); ++i)
    if (dist[i] > dist[first] + len) return static_cast<long>(i);
  return -1;
}

// For every segment (first frame, length index): the frame that ends it, -1 where the path is too short.
template <typename Real>
std::vector<std::vector<long>> segment_ends(const std::vector<Pose>& gt, const MetricOptions& o) {
  const std::vector<Real> dist = trajectory_distances<Real>(gt);
  std::vector<std::vector<long>> ends;
  for (size_t first = 0; first < gt.size(); first += o.step_size) {
    ends.emplace_back();
    for (double len : o.lengths)
      ends.back().push_back(last_frame_from_segment_length(dist, first, static_cast<Real>(len)));
  }
  return ends;
}

Eigen::Matrix3Xd positions(const std::vector<const Pose*>& poses) {
  Eigen::Matrix3Xd P(3, poses.size());
  for (size_t i = 0; i < poses.size(); ++i) P.col(i) = poses[i]->translation();
  return P;
}

// Sim(3)/SE(3) aligning est positions onto gt positions (Umeyama 1991); identity for < 3 points.
Eigen::Matrix4d umeyama(const std::vector<const Pose*>& est, const std::vector<const Pose*>& gt, bool with_scale) {
  if (est.size() < 3) return Eigen::Matrix4d::Identity();
  return Eigen::umeyama(positions(est), positions(gt), with_scale);
}

// Applies p -> s R p + t to a pose's position and R to its rotation (kitti-odom-eval's alignment).
Pose apply_similarity(const Eigen::Matrix4d& S, const Pose& T) {
  const double s = S.topLeftCorner<3, 3>().col(0).norm();
  const Eigen::Matrix3d R = S.topLeftCorner<3, 3>() / s;
  Pose out = Pose::Identity();
  out.linear() = R * T.linear();
  out.translation() = s * R * T.translation() + S.topRightCorner<3, 1>();
  return out;
}

double rmse(const std::vector<double>& e) {
  if (e.empty()) return 0;
  double s = 0;
  for (double x : e) s += x * x;
  return std::sqrt(s / e.size());
}

double mean(const std::vector<double>& e) {
  return e.empty() ? 0.0 : std::accumulate(e.begin(), e.end(), 0.0) / e.size();
}

// evo's filter_pairs_by_path (all_pairs = false): frames where the path since the last kept frame
// reaches delta, consecutive kept frames paired.
std::vector<std::pair<size_t, size_t>> pairs_by_path(const std::vector<const Pose*>& poses, double delta) {
  std::vector<size_t> ids;
  double path = 0;
  for (size_t i = 0; i < poses.size(); ++i) {
    if (i > 0) path += (poses[i]->translation() - poses[i - 1]->translation()).norm();
    if (path >= delta) {
      ids.push_back(i);
      path = 0;
    }
  }
  std::vector<std::pair<size_t, size_t>> pairs;
  for (size_t k = 1; k < ids.size(); ++k) pairs.emplace_back(ids[k - 1], ids[k]);
  return pairs;
}

}  // namespace

Alignment parse_alignment(const std::string& name) {
  if (name == "none") return Alignment::none;
  if (name == "scale") return Alignment::scale;
  if (name == "6dof") return Alignment::six_dof;
  if (name == "7dof") return Alignment::seven_dof;
  fail("unknown alignment '", name, "' (expected none, scale, 6dof or 7dof)");
}

std::string alignment_name(Alignment a) {
  switch (a) {
    case Alignment::none:
      return "none";
    case Alignment::scale:
      return "scale";
    case Alignment::six_dof:
      return "6dof";
    case Alignment::seven_dof:
      return "7dof";
  }
  return "?";
}

namespace {

void check_inputs(const std::vector<Pose>& gt, const std::vector<Pose>& est, const std::vector<long>& est_frames,
                  const MetricOptions& options) {
  if (est.empty()) fail("the estimated trajectory is empty");
  if (options.step_size < 1) fail("evaluate_odometry: segment step must be >= 1 frame, got ", options.step_size);
  if (est.size() != est_frames.size())
    fail("evaluate_odometry: ", est.size(), " poses but ", est_frames.size(), " frame indices");
  for (size_t k = 0; k < est_frames.size(); ++k) {
    if (est_frames[k] < 0 || static_cast<size_t>(est_frames[k]) >= gt.size())
      fail("estimated frame ", est_frames[k], " has no ground truth (", gt.size(), " frames)");
    if (k > 0 && est_frames[k] <= est_frames[k - 1]) fail("estimated frame indices must increase");
  }
}

// Both trajectories relative to the first estimated frame; ground truth frames without an estimate
// are transformed too (kitti-odom-eval leaves them, which is the same when gt[0] = I).
struct Relative {
  std::vector<Pose> gt, est;
};
Relative relative_to_first(const std::vector<Pose>& gt_in, const std::vector<Pose>& est_in,
                           const std::vector<long>& est_frames) {
  const Pose gt0_inv = inv(gt_in[static_cast<size_t>(est_frames.front())]), est0_inv = inv(est_in.front());
  Relative r;
  for (const Pose& T : gt_in) r.gt.push_back(gt0_inv * T);
  for (const Pose& T : est_in) r.est.push_back(est0_inv * T);
  return r;
}

// Aligns est to the matched gt poses in place (options.align); returns the scale applied.
double align_estimate(const std::vector<Pose>& gt, std::vector<Pose>& est, const std::vector<long>& est_frames,
                      Alignment align) {
  std::vector<const Pose*> est_ptr, gt_ptr;  // matched pairs
  for (size_t k = 0; k < est.size(); ++k) {
    est_ptr.push_back(&est[k]);
    gt_ptr.push_back(&gt[static_cast<size_t>(est_frames[k])]);
  }
  if (align == Alignment::scale) {
    // kitti-odom-eval's scale_lse_solver: s = sum(x . y) / sum(x . x) over positions.
    double xy = 0, xx = 0;
    for (size_t k = 0; k < est.size(); ++k) {
      xy += est_ptr[k]->translation().dot(gt_ptr[k]->translation());
      xx += est_ptr[k]->translation().squaredNorm();
    }
    const double scale = xx > 0 ? xy / xx : 1.0;
    for (Pose& T : est) T.translation() *= scale;
    return scale;
  }
  if (align == Alignment::none) return 1.0;
  const Eigen::Matrix4d S = umeyama(est_ptr, gt_ptr, align == Alignment::seven_dof);
  for (Pose& T : est) T = apply_similarity(S, T);
  return S.topLeftCorner<3, 3>().col(0).norm();
}

// The devkit's calcSequenceErrors and its means (overall and per segment length).
void segment_errors(const std::vector<Pose>& gt, const std::vector<Pose>& est, const std::vector<long>& est_frames,
                    const MetricOptions& options, OdometryMetrics& m) {
  std::vector<long> est_index(gt.size(), -1);
  for (size_t k = 0; k < est_frames.size(); ++k) est_index[static_cast<size_t>(est_frames[k])] = static_cast<long>(k);
  const std::vector<std::vector<long>> ends =
      options.align == Alignment::none ? segment_ends<float>(gt, options) : segment_ends<double>(gt, options);
  const size_t nl = options.lengths.size();
  std::vector<double> t_sum(nl, 0), r_sum(nl, 0);
  std::vector<int> count(nl, 0);
  for (size_t first = 0, row = 0; first < gt.size(); first += options.step_size, ++row) {
    for (size_t li = 0; li < nl; ++li) {
      const double len = options.lengths[li];
      const long last = ends[row][li];
      if (last < 0 || est_index[first] < 0 || est_index[static_cast<size_t>(last)] < 0) continue;
      const Pose delta_gt = inv(gt[first]) * gt[static_cast<size_t>(last)];
      const Pose delta_est = inv(est[static_cast<size_t>(est_index[first])]) *
                             est[static_cast<size_t>(est_index[static_cast<size_t>(last)])];
      const Pose E = inv(delta_est) * delta_gt;
      SegmentError s;
      s.first_frame = first;
      s.length_m = len;
      s.t_err = E.translation().norm() / len;
      s.r_err = rotation_error(E) / len;
      s.speed = len / (0.1 * static_cast<double>(last - static_cast<long>(first) + 1));
      m.segments.push_back(s);
      t_sum[li] += s.t_err;
      r_sum[li] += s.r_err;
      ++count[li];
    }
  }
  double t_all = 0, r_all = 0;
  for (const SegmentError& s : m.segments) {
    t_all += s.t_err;
    r_all += s.r_err;
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (!m.segments.empty()) {
    m.t_err_pct = 100.0 * t_all / m.segments.size();
    m.r_err_deg_per_100m = r_all / m.segments.size() * 180.0 / M_PI * 100.0;
  } else {
    m.t_err_pct = m.r_err_deg_per_100m = nan;
  }
  for (size_t li = 0; li < nl; ++li) {
    m.t_err_by_length_pct.push_back(count[li] ? 100.0 * t_sum[li] / count[li] : nan);
    m.r_err_by_length_deg.push_back(count[li] ? r_sum[li] / count[li] * 180.0 / M_PI * 100.0 : nan);
  }
}

// ATE and consecutive-frame RPE (kitti-odom-eval compute_ATE / compute_RPE) on the aligned poses.
void ate_and_rpe(const std::vector<Pose>& gt, const std::vector<Pose>& est, const std::vector<long>& est_frames,
                 OdometryMetrics& m) {
  std::vector<double> ate, rpe_t, rpe_r;
  for (size_t k = 0; k < est.size(); ++k) {
    const Pose& g = gt[static_cast<size_t>(est_frames[k])];
    ate.push_back((g.translation() - est[k].translation()).norm());
    m.gt_positions.push_back(g.translation());
    m.est_positions.push_back(est[k].translation());
    if (k + 1 < est.size() && est_frames[k + 1] == est_frames[k] + 1) {
      const Pose gt_rel = inv(g) * gt[static_cast<size_t>(est_frames[k + 1])];
      const Pose est_rel = inv(est[k]) * est[k + 1];
      const Pose E = inv(gt_rel) * est_rel;
      rpe_t.push_back(E.translation().norm());
      rpe_r.push_back(rotation_error(E) * 180.0 / M_PI);
    }
  }
  m.ate_m = rmse(ate);
  m.rpe_trans_m = mean(rpe_t);
  m.rpe_rot_deg = mean(rpe_r);
}

// evo: APE after SE(3) (or Sim(3) for 7dof) Umeyama on the raw poses, and RPE by path distance.
void evo_metrics(const std::vector<Pose>& gt_in, const std::vector<Pose>& est_in, const std::vector<long>& est_frames,
                 const MetricOptions& options, OdometryMetrics& m) {
  std::vector<const Pose*> raw_est, raw_gt;
  for (size_t k = 0; k < est_in.size(); ++k) {
    raw_est.push_back(&est_in[k]);
    raw_gt.push_back(&gt_in[static_cast<size_t>(est_frames[k])]);
  }
  const Eigen::Matrix4d S = umeyama(raw_est, raw_gt, options.align == Alignment::seven_dof);
  std::vector<Pose> aligned(raw_est.size());
  std::vector<const Pose*> aligned_ptr;
  std::vector<double> ape;
  for (size_t k = 0; k < raw_est.size(); ++k) {
    aligned[k] = apply_similarity(S, *raw_est[k]);
    aligned_ptr.push_back(&aligned[k]);
    ape.push_back((aligned[k].translation() - raw_gt[k]->translation()).norm());
  }
  m.ape_trans_rmse_m = rmse(ape);
  if (options.rpe_delta_m <= 0) return;
  // evo_rpe: pairs by path distance along the aligned estimate, E = inv(gt_i^-1 gt_j) (est_i^-1 est_j).
  std::vector<double> et, er;
  for (const auto& [i, j] : pairs_by_path(aligned_ptr, options.rpe_delta_m)) {
    const Pose E = inv(inv(*raw_gt[i]) * *raw_gt[j]) * (inv(aligned[i]) * aligned[j]);
    et.push_back(E.translation().norm());
    er.push_back(rotation_error(E) * 180.0 / M_PI);
  }
  m.rpe_delta_m = options.rpe_delta_m;
  m.rpe_delta_pairs = et.size();
  m.rpe_delta_trans_rmse_m = rmse(et);
  m.rpe_delta_rot_rmse_deg = rmse(er);
}

}  // namespace

OdometryMetrics evaluate_odometry(const std::vector<Pose>& gt_in, const std::vector<Pose>& est_in,
                                  const std::vector<long>& est_frames, const MetricOptions& options) {
  check_inputs(gt_in, est_in, est_frames, options);
  Relative r = relative_to_first(gt_in, est_in, est_frames);
  OdometryMetrics m;
  m.align = options.align;
  m.frames = r.est.size();
  m.scale = align_estimate(r.gt, r.est, est_frames, options.align);
  segment_errors(r.gt, r.est, est_frames, options, m);
  ate_and_rpe(r.gt, r.est, est_frames, m);
  evo_metrics(gt_in, est_in, est_frames, options, m);
  return m;
}

OdometryMetrics evaluate_odometry(const std::vector<Pose>& gt, const std::vector<Pose>& est,
                                  const MetricOptions& options) {
  std::vector<long> frames(est.size());
  std::iota(frames.begin(), frames.end(), 0L);
  return evaluate_odometry(gt, est, frames, options);
}

}  // namespace nb
