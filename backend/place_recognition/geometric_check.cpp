#include "backend/place_recognition/geometric_check.h"

#include <algorithm>

#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "nb/base/error.h"

namespace nb::place {

GeometricCheckConfig read_geometric_check_config(ConfigReader r) {
  GeometricCheckConfig c;
  r.get("max_hamming", c.max_hamming, 0, 256);
  r.get("ratio", c.ratio, 0.1, 1.0);
  r.get("min_inliers", c.min_inliers, 5, 100000);
  r.get("essential_threshold_px", c.essential_threshold_px, 0.01, 100.0);
  r.get("pnp_threshold_px", c.pnp_threshold_px, 0.01, 100.0);
  r.get("pnp_iterations", c.pnp_iterations, 10, 100000);
  r.get("confidence", c.confidence, 0.5, 0.999999);
  r.finish();
  return c;
}

namespace {

// For each feature of fa its nearest in fb if within max_hamming and Lowe's ratio; appended to out.
void match_group(const std::vector<uint32_t>& fa, const std::vector<Descriptor>& a, const std::vector<uint32_t>& fb,
                 const std::vector<Descriptor>& b, int max_hamming, double ratio, std::vector<Match>& out) {
  for (uint32_t ia : fa) {
    int best = 257, second = 257;
    uint32_t best_b = 0;
    for (uint32_t ib : fb) {
      const int d = hamming(a[ia], b[ib]);
      if (d < best)
        second = best, best = d, best_b = ib;
      else if (d < second)
        second = d;
    }
    if (best <= max_hamming && best < ratio * second) out.push_back({ia, best_b, best});
  }
}

// One-to-one: the closest a for each b (a is unique already: it is matched once).
std::vector<Match> one_to_one(std::vector<Match> candidates) {
  std::sort(candidates.begin(), candidates.end(),
            [](const Match& x, const Match& y) { return x.b != y.b ? x.b < y.b : x.distance < y.distance; });
  std::vector<Match> out;
  for (const Match& m : candidates)
    if (out.empty() || out.back().b != m.b) out.push_back(m);
  return out;
}

std::vector<uint32_t> all_indices(size_t n) {
  std::vector<uint32_t> v(n);
  for (size_t i = 0; i < n; ++i) v[i] = static_cast<uint32_t>(i);
  return v;
}

}  // namespace

std::vector<Match> match_guided(const FeatureVector& direct_a, const std::vector<Descriptor>& a,
                                const FeatureVector& direct_b, const std::vector<Descriptor>& b, int max_hamming,
                                double ratio) {
  std::vector<Match> candidates;
  for_each_shared_node(direct_a, direct_b, [&](const std::vector<uint32_t>& fa, const std::vector<uint32_t>& fb) {
    match_group(fa, a, fb, b, max_hamming, ratio, candidates);
  });
  return one_to_one(std::move(candidates));
}

std::vector<Match> match_brute_force(const std::vector<Descriptor>& a, const std::vector<Descriptor>& b,
                                     int max_hamming, double ratio) {
  std::vector<Match> candidates;
  match_group(all_indices(a.size()), a, all_indices(b.size()), b, max_hamming, ratio, candidates);
  return one_to_one(std::move(candidates));
}

namespace {

cv::Mat camera_matrix(const PinholeCamera& c) {
  return (cv::Mat_<double>(3, 3) << c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1);
}

Pose pose_from(const cv::Mat& R, const cv::Mat& t) {
  Eigen::Matrix3d Re;
  Eigen::Vector3d te;
  cv::cv2eigen(R, Re);
  cv::cv2eigen(t, te);
  Pose T = Pose::Identity();
  T.linear() = Re;
  T.translation() = te;
  return T;
}

}  // namespace

GeometricResult verify_essential(const std::vector<cv::Point2f>& points_a, const std::vector<cv::Point2f>& points_b,
                                 const std::vector<Match>& matches, const PinholeCamera& camera,
                                 const GeometricCheckConfig& config) {
  GeometricResult r;
  r.matches = static_cast<int>(matches.size());
  if (r.matches < std::max(5, config.min_inliers)) return r;
  std::vector<cv::Point2f> pa, pb;
  for (const Match& m : matches) pa.push_back(points_a[m.a]), pb.push_back(points_b[m.b]);
  const cv::Mat K = camera_matrix(camera);
  cv::Mat mask;
  // Points of b as the first view: recoverPose then gives x_a = R x_b + t, i.e. T_a_b.
  const cv::Mat E = cv::findEssentialMat(pb, pa, K, cv::RANSAC, config.confidence, config.essential_threshold_px, mask);
  if (E.rows != 3 || E.cols != 3) return r;  // degenerate, or several solutions stacked
  // Inliers are the epipolar RANSAC inliers; the cheirality test of the decomposition would reject most of
  // them when the revisit is from nearly the same position (tiny baseline), a normal case for loops.
  for (int i = 0; i < mask.rows; ++i)
    if (mask.at<uint8_t>(i)) r.inlier_matches.push_back(matches[static_cast<size_t>(i)]);
  r.inliers = static_cast<int>(r.inlier_matches.size());
  cv::Mat R, t;
  cv::recoverPose(E, pb, pa, K, R, t, mask);
  r.T_a_b = pose_from(R, t);
  r.accepted = r.inliers >= config.min_inliers;
  return r;
}

GeometricResult verify_pnp(const std::vector<cv::Point2f>& points_a, const std::vector<float>& depth_a,
                           const std::vector<cv::Point2f>& points_b, const std::vector<Match>& matches,
                           const PinholeCamera& camera, const GeometricCheckConfig& config) {
  GeometricResult r;
  r.matches = static_cast<int>(matches.size());
  r.metric = true;
  std::vector<cv::Point3f> object;
  std::vector<cv::Point2f> image;
  std::vector<Match> used;
  for (const Match& m : matches) {
    const float z = depth_a.at(m.a);
    if (!(z > 0)) continue;
    const cv::Point2f& p = points_a[m.a];
    object.emplace_back(static_cast<float>((p.x - camera.cx) / camera.fx * z),
                        static_cast<float>((p.y - camera.cy) / camera.fy * z), z);
    image.push_back(points_b[m.b]);
    used.push_back(m);
  }
  if (static_cast<int>(object.size()) < std::max(6, config.min_inliers)) return r;
  cv::Mat rvec, tvec, R;
  std::vector<int> inliers;
  if (!cv::solvePnPRansac(object, image, camera_matrix(camera), cv::noArray(), rvec, tvec, false, config.pnp_iterations,
                          static_cast<float>(config.pnp_threshold_px), config.confidence, inliers, cv::SOLVEPNP_EPNP))
    return r;
  cv::Rodrigues(rvec, R);
  r.T_a_b = pose_from(R, tvec).inverse();  // PnP gives T_b_a: points of a into camera b
  r.inliers = static_cast<int>(inliers.size());
  for (int i : inliers) r.inlier_matches.push_back(used[static_cast<size_t>(i)]);
  r.accepted = r.inliers >= config.min_inliers;
  return r;
}

}  // namespace nb::place
