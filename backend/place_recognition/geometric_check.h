// Geometric verification of a loop candidate: matching guided by the direct index (or over all pairs), then RANSAC on
// the essential matrix (monocular) or PnP (earlier frame with depth), a minimum inlier count and the pose T_a_b.
#pragma once
#include <vector>

#include <opencv2/core.hpp>

#include "backend/place_recognition/binary_descriptor.h"
#include "backend/place_recognition/feature_vector.h"
#include "nb/config/config_reader.h"
#include "nb/data/pinhole_camera.h"
#include "nb/geometry/se3.h"

namespace nb::place {

struct GeometricCheckConfig {
  int max_hamming = 50;  // largest descriptor distance of a match
  double ratio = 0.8;    // best / second best distance (Lowe's test) within a shared node
  int min_inliers = 30;
  double essential_threshold_px = 1.5;  // RANSAC distance to the epipolar line
  double pnp_threshold_px = 3.0;        // RANSAC reprojection error
  int pnp_iterations = 300;
  double confidence = 0.999;
};
GeometricCheckConfig read_geometric_check_config(ConfigReader reader);

struct Match {
  uint32_t a = 0, b = 0;  // feature indices in image a and image b
  int distance = 0;
};

// One-to-one matches between features of a and b that share a direct-index node.
std::vector<Match> match_guided(const FeatureVector& direct_a, const std::vector<Descriptor>& a,
                                const FeatureVector& direct_b, const std::vector<Descriptor>& b, int max_hamming,
                                double ratio);
// The same over all pairs (no vocabulary: learned place recognition).
std::vector<Match> match_brute_force(const std::vector<Descriptor>& a, const std::vector<Descriptor>& b,
                                     int max_hamming, double ratio);

struct GeometricResult {
  bool accepted = false;  // inliers >= min_inliers
  int matches = 0;
  int inliers = 0;
  Pose T_a_b = Pose::Identity();  // maps points of camera b into camera a
  bool metric = false;            // false: translation has unit length (essential matrix)
  std::vector<Match> inlier_matches;
};

// Essential matrix (cv::findEssentialMat, RANSAC; inliers = matches within the epipolar threshold) and its
// decomposition (cv::recoverPose, cheirality) for the pose.
GeometricResult verify_essential(const std::vector<cv::Point2f>& points_a, const std::vector<cv::Point2f>& points_b,
                                 const std::vector<Match>& matches, const PinholeCamera& camera,
                                 const GeometricCheckConfig& config);
// PnP (cv::solvePnPRansac) with points of a lifted by their depth (<= 0: unknown, not used).
GeometricResult verify_pnp(const std::vector<cv::Point2f>& points_a, const std::vector<float>& depth_a,
                           const std::vector<cv::Point2f>& points_b, const std::vector<Match>& matches,
                           const PinholeCamera& camera, const GeometricCheckConfig& config);

}  // namespace nb::place
