#include "nb/refine/direct_alignment.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "nb/base/error.h"

namespace nb {
namespace {

using Vec8 = Eigen::Matrix<double, 8, 1>;
using Mat8 = Eigen::Matrix<double, 8, 8>;

// Bilinear samples of three CV_32F images of one size at (u, v), the weights computed once; false unless all
// four neighbours are inside.
bool sample(const cv::Mat& a, const cv::Mat& b, const cv::Mat& c, double u, double v, double& out_a, double& out_b,
            double& out_c) {
  const double fu = std::floor(u), fv = std::floor(v);
  const int u0 = static_cast<int>(fu), v0 = static_cast<int>(fv);
  if (u0 < 0 || v0 < 0 || u0 + 1 >= a.cols || v0 + 1 >= a.rows) return false;
  const double du = u - fu, dv = v - fv;
  const double w00 = (1 - dv) * (1 - du), w01 = (1 - dv) * du, w10 = dv * (1 - du), w11 = dv * du;
  const auto at = [&](const cv::Mat& m) {
    const float* r0 = m.ptr<float>(v0);
    const float* r1 = m.ptr<float>(v0 + 1);
    return w00 * r0[u0] + w01 * r0[u0 + 1] + w10 * r1[u0] + w11 * r1[u0 + 1];
  };
  out_a = at(a);
  out_b = at(b);
  out_c = at(c);
  return true;
}

cv::Mat halved(const cv::Mat& m) {
  cv::Mat out;
  cv::resize(m, out, cv::Size(m.cols / 2, m.rows / 2), 0, 0, cv::INTER_AREA);  // 2x2 box at exact halves
  return out;
}

double huber_cost(double r, double k) {
  const double a = std::abs(r);
  return a <= k ? 0.5 * r * r : k * (a - 0.5 * k);
}

// The reference's pixels used at one level: valid depth, inside a 1-pixel border, gradient above the
// threshold, the `max_pixels` strongest.
std::vector<ReferencePoint> select_points(const ImagePyramid& ref, const cv::Mat& depth, const Eigen::Matrix3d& K,
                                          int level, const DirectAlignmentOptions& o) {
  const cv::Mat &I = ref.intensity[level], &gx = ref.grad_x[level], &gy = ref.grad_y[level];
  std::vector<std::pair<float, cv::Point>> candidates;
  const float min_sq = static_cast<float>(o.min_gradient * o.min_gradient);
  for (int v = 1; v + 1 < I.rows; ++v)
    for (int u = 1; u + 1 < I.cols; ++u) {
      const float d = depth.at<float>(v, u);
      const float g = gx.at<float>(v, u) * gx.at<float>(v, u) + gy.at<float>(v, u) * gy.at<float>(v, u);
      if (std::isfinite(d) && d > 0 && g >= min_sq) candidates.push_back({g, {u, v}});
    }
  if (o.max_pixels > 0 && candidates.size() > static_cast<size_t>(o.max_pixels)) {
    std::nth_element(candidates.begin(), candidates.begin() + o.max_pixels, candidates.end(),
                     [](const auto& a, const auto& b) { return a.first > b.first; });
    candidates.resize(static_cast<size_t>(o.max_pixels));
  }
  const Eigen::Matrix3d K_inv = K.inverse();
  std::vector<ReferencePoint> points;
  points.reserve(candidates.size());
  for (const auto& [g, p] : candidates)
    points.push_back({depth.at<float>(p) * (K_inv * Eigen::Vector3d(p.x, p.y, 1)), I.at<float>(p)});
  return points;
}

// photometric_residual at gain e^a, computed once per linearisation rather than once per pixel.
bool residual_at_gain(const Eigen::Vector3d& X_ref, double I_ref, const Pose& T_target_ref, double gain, double offset,
                      const cv::Mat& target, const cv::Mat& grad_x, const cv::Mat& grad_y, const Eigen::Matrix3d& K,
                      PhotometricResidual& out) {
  const Eigen::Vector3d q = T_target_ref * X_ref;
  if (q.z() <= 1e-6) return false;
  const double iz = 1.0 / q.z(), fx = K(0, 0), fy = K(1, 1);
  const double u = fx * q.x() * iz + K(0, 2), v = fy * q.y() * iz + K(1, 2);
  double I = 0, gx = 0, gy = 0;
  if (!sample(target, grad_x, grad_y, u, v, I, gx, gy)) return false;
  out.r = gain * I + offset - I_ref;
  // d r / d q = gain * grad I * d pi / d q; q moves by delta_t + delta_w x q under exp(delta).
  const Eigen::Vector3d G =
      gain * Eigen::Vector3d(gx * fx * iz, gy * fy * iz, -(gx * fx * q.x() + gy * fy * q.y()) * iz * iz);
  out.J.head<3>() = G;
  out.J.segment<3>(3) = q.cross(G);
  out.J[6] = gain * I;
  out.J[7] = 1;
  return true;
}

struct Linearisation {
  Mat8 H = Mat8::Zero();
  Vec8 g = Vec8::Zero();
  double cost = 0, squares = 0;
  int valid = 0;
};

struct Estimate {
  Pose T;
  double log_gain, offset;
};

// Gauss-Newton system of the Huber cost at `x`; a point that leaves the image costs as much as a residual at
// the threshold, so that inliers gain nothing by leaving the view (an outlier still costs less outside).
Linearisation linearise(const std::vector<ReferencePoint>& points, const Estimate& x, const ImagePyramid& target,
                        int level, const Eigen::Matrix3d& K, double k) {
  Linearisation L;
  PhotometricResidual pr;
  const double gain = std::exp(x.log_gain);
  for (const ReferencePoint& p : points) {
    if (!residual_at_gain(p.X, p.intensity, x.T, gain, x.offset, target.intensity[level], target.grad_x[level],
                          target.grad_y[level], K, pr)) {
      L.cost += 0.5 * k * k;
      continue;
    }
    const double w = std::abs(pr.r) <= k ? 1.0 : k / std::abs(pr.r);
    L.H.selfadjointView<Eigen::Lower>().rankUpdate(pr.J, w);
    L.g += w * pr.r * pr.J;
    L.cost += huber_cost(pr.r, k);
    L.squares += pr.r * pr.r;
    ++L.valid;
  }
  L.H = L.H.selfadjointView<Eigen::Lower>();
  return L;
}

// Levenberg-Marquardt at one level; returns the steps taken.
int align_level(const std::vector<ReferencePoint>& points, const ImagePyramid& target, int level,
                const Eigen::Matrix3d& K, const DirectAlignmentOptions& o, Estimate& x, Linearisation& L) {
  const int n = o.brightness ? 8 : 6;
  double lambda = 1e-4;
  L = linearise(points, x, target, level, K, o.huber);
  int steps = 0;
  while (steps < o.iterations && L.valid >= n) {
    ++steps;
    Eigen::MatrixXd A = L.H.topLeftCorner(n, n);
    A.diagonal() *= 1 + lambda;
    A.diagonal().array() += 1e-9;
    const Eigen::VectorXd dx = A.ldlt().solve(-L.g.head(n));
    if (!dx.allFinite()) break;
    Estimate candidate = x;
    candidate.T = se3::exp(dx.head<6>()) * x.T;
    if (o.brightness) candidate.log_gain += dx[6], candidate.offset += dx[7];
    Linearisation next = linearise(points, candidate, target, level, K, o.huber);
    if (next.cost < L.cost) {
      x = candidate;
      L = next;
      lambda = std::max(lambda * 0.5, 1e-8);
      if (dx.head<3>().norm() < o.stop_translation && dx.segment<3>(3).norm() < o.stop_rotation) break;
    } else {
      lambda *= 10;
      if (lambda > 1e4) break;
    }
  }
  return steps;
}

}  // namespace

ImagePyramid image_pyramid(const cv::Mat& grey, int levels) {
  if (grey.type() != CV_32F) fail("image_pyramid: the image must be CV_32F");
  if ((grey.cols >> (levels - 1)) < 3 || (grey.rows >> (levels - 1)) < 3)
    fail("image pyramid: ", levels, " levels of a ", grey.cols, "x", grey.rows,
         " image leave fewer than 3 pixels a side");
  ImagePyramid p;
  for (int l = 0; l < levels; ++l) {
    p.intensity.push_back(l == 0 ? grey : halved(p.intensity.back()));
    cv::Mat gx, gy;
    cv::Sobel(p.intensity.back(), gx, CV_32F, 1, 0, 1, 0.5, 0, cv::BORDER_REPLICATE);  // (I(u+1) - I(u-1)) / 2
    cv::Sobel(p.intensity.back(), gy, CV_32F, 0, 1, 1, 0.5, 0, cv::BORDER_REPLICATE);
    p.grad_x.push_back(gx);
    p.grad_y.push_back(gy);
  }
  return p;
}

std::vector<cv::Mat> depth_pyramid(const cv::Mat& depth, int levels) {
  if (depth.type() != CV_32F) fail("depth_pyramid: the depth must be CV_32F");
  // Unknown depth as inverse depth 0 with weight 0: a coarse pixel averages its known children only.
  cv::Mat inverse(depth.size(), CV_32F), known(depth.size(), CV_32F);
  for (int v = 0; v < depth.rows; ++v)
    for (int u = 0; u < depth.cols; ++u) {
      const float d = depth.at<float>(v, u);
      const bool ok = std::isfinite(d) && d > 0;
      inverse.at<float>(v, u) = ok ? 1.0f / d : 0.0f;
      known.at<float>(v, u) = ok ? 1.0f : 0.0f;
    }
  std::vector<cv::Mat> out{depth};
  for (int l = 1; l < levels; ++l) {
    inverse = halved(inverse);
    known = halved(known);
    cv::Mat d(inverse.size(), CV_32F);
    for (int v = 0; v < d.rows; ++v)
      for (int u = 0; u < d.cols; ++u) {
        const float w = known.at<float>(v, u), inv = inverse.at<float>(v, u);
        d.at<float>(v, u) = w > 0 && inv > 0 ? w / inv : 0.0f;
      }
    out.push_back(d);
  }
  return out;
}

Eigen::Matrix3d intrinsics_at_level(const Eigen::Matrix3d& K, int level) {
  const double s = std::ldexp(1.0, -level);
  Eigen::Matrix3d Kl = K;
  Kl(0, 0) *= s;
  Kl(1, 1) *= s;
  Kl(0, 2) = (K(0, 2) + 0.5) * s - 0.5;
  Kl(1, 2) = (K(1, 2) + 0.5) * s - 0.5;
  return Kl;
}

bool photometric_residual(const Eigen::Vector3d& X_ref, double I_ref, const Pose& T_target_ref, double log_gain,
                          double offset, const cv::Mat& target, const cv::Mat& grad_x, const cv::Mat& grad_y,
                          const Eigen::Matrix3d& K, PhotometricResidual& out) {
  return residual_at_gain(X_ref, I_ref, T_target_ref, std::exp(log_gain), offset, target, grad_x, grad_y, K, out);
}

AlignmentReference alignment_reference(const ImagePyramid& ref, const std::vector<cv::Mat>& ref_depth,
                                       const Eigen::Matrix3d& K, const DirectAlignmentOptions& o) {
  AlignmentReference out;
  for (const int level : o.levels) {
    const size_t l = static_cast<size_t>(level);
    if (level < 0 || l >= ref.intensity.size() || l >= ref_depth.size())
      fail("align_frames: level ", level, " is not in the reference's pyramids (", ref.intensity.size(), " levels)");
    if (out.points.size() <= l) out.points.resize(l + 1);
    out.points[l] = select_points(ref, ref_depth[l], intrinsics_at_level(K, level), level, o);
  }
  return out;
}

AlignmentResult align_frames(const ImagePyramid& ref, const std::vector<cv::Mat>& ref_depth, const ImagePyramid& target,
                             const Eigen::Matrix3d& K, const Pose& T_target_ref_start,
                             const DirectAlignmentOptions& o) {
  return align_frames(alignment_reference(ref, ref_depth, K, o), target, K, T_target_ref_start, o);
}

AlignmentResult align_frames(const AlignmentReference& ref, const ImagePyramid& target, const Eigen::Matrix3d& K,
                             const Pose& T_target_ref_start, const DirectAlignmentOptions& o) {
  Estimate x{T_target_ref_start, 0.0, 0.0};
  AlignmentResult result;
  for (const int level : o.levels) {
    const size_t l = static_cast<size_t>(level);
    if (level < 0 || l >= ref.points.size() || l >= target.intensity.size())
      fail("align_frames: level ", level, " is not in the reference or the target pyramid (", target.intensity.size(),
           " levels)");
    const Eigen::Matrix3d Kl = intrinsics_at_level(K, level);
    const std::vector<ReferencePoint>& points = ref.points[l];
    Linearisation L;
    result.iterations += align_level(points, target, level, Kl, o, x, L);
    result.pixels = static_cast<int>(points.size());
    result.rms = L.valid > 0 ? std::sqrt(L.squares / L.valid) : 0;
  }
  result.T_target_ref = x.T;
  result.log_gain = x.log_gain;
  result.offset = x.offset;
  return result;
}

}  // namespace nb
