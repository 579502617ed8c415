// Direct photometric alignment of two frames (SVO / DSO style): the pose T_target_ref, started at a guess
// (the pose net's edge), moved by Levenberg-Marquardt on se(3) with analytic Jacobians to the minimum of the
// Huber-weighted intensity error of the reference's high-gradient pixels under its depth, coarse to fine,
// optionally with an affine brightness change per pair (DSO's exposure model). Torch-free.
#pragma once
#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <vector>

#include "nb/geometry/se3.h"

namespace nb {

struct DirectAlignmentOptions {
  std::vector<int> levels{2, 1, 0};  // pyramid levels (images 2^level times smaller), aligned at in this order
  int iterations = 10;               // Levenberg-Marquardt steps per level at most
  double huber = 0.04;               // Huber threshold on the intensity residual (intensities in [0, 1])
  double min_gradient = 0.01;        // pixels whose intensity gradient (per pixel) is below are not used
  int max_pixels = 3000;             // at most this many pixels per level: the strongest gradients
  bool brightness = true;            // an affine brightness e^a I + b of the target per pair
  double stop_translation = 1e-4;    // a level ends when a step moves less than this (metres) ...
  double stop_rotation = 1e-5;       // ... and this (radians)
};

// One frame's grey image pyramid with its central-difference gradients (level l: 2^l times smaller, box
// filtered as the training's downsampling).
struct ImagePyramid {
  std::vector<cv::Mat> intensity, grad_x, grad_y;  // CV_32F
};
// grey: CV_32F in [0, 1]; levels: the finest level is the image itself, then `levels - 1` halvings.
ImagePyramid image_pyramid(const cv::Mat& grey, int levels);

// A depth map (CV_32F metres, 0 or non-finite where unknown) at each level: inverse depth box-averaged.
std::vector<cv::Mat> depth_pyramid(const cv::Mat& depth, int levels);

// Intrinsics at pyramid level `level` of the full-size K (pixel centres kept: c' = (c + 0.5) / 2^l - 0.5).
Eigen::Matrix3d intrinsics_at_level(const Eigen::Matrix3d& K, int level);

struct AlignmentResult {
  Pose T_target_ref = Pose::Identity();
  double log_gain = 0, offset = 0;  // target intensity e^a I + b matches the reference
  int pixels = 0;                   // pixels used at the last level aligned
  int iterations = 0;               // accepted and rejected steps over all levels
  double rms = 0;                   // final root mean square residual at the last level (visible pixels)
};

// One pixel's residual r = e^a I_t(pi(K T X)) + b - I_r with X its reference point, and dr/d[delta; a; b]
// for T <- exp(delta) T ([translation; rotation] order). False where the point leaves the target image or
// is behind it.
struct PhotometricResidual {
  double r = 0;
  Eigen::Matrix<double, 8, 1> J;
};
bool photometric_residual(const Eigen::Vector3d& X_ref, double I_ref, const Pose& T_target_ref, double log_gain,
                          double offset, const cv::Mat& target, const cv::Mat& grad_x, const cv::Mat& grad_y,
                          const Eigen::Matrix3d& K, PhotometricResidual& out);

// The reference frame's side of its alignments: at each level of options.levels, its pixels with a valid depth
// inside a 1-pixel border whose gradient passes min_gradient, the max_pixels strongest, as 3D points. Chosen
// once per reference and reused by every target aligned to it (key-frame tracking).
struct ReferencePoint {
  Eigen::Vector3d X;  // in the reference camera
  double intensity;
};
struct AlignmentReference {
  std::vector<std::vector<ReferencePoint>> points;  // indexed by level (empty at levels not aligned at)
};
// K at level 0; the pyramids must hold every level of options.levels.
AlignmentReference alignment_reference(const ImagePyramid& ref, const std::vector<cv::Mat>& ref_depth,
                                       const Eigen::Matrix3d& K, const DirectAlignmentOptions& options);

// Aligns `target` to the reference, K at level 0. The target pyramid must hold every level of options.levels.
AlignmentResult align_frames(const AlignmentReference& ref, const ImagePyramid& target, const Eigen::Matrix3d& K,
                             const Pose& T_target_ref_start, const DirectAlignmentOptions& options);
// The same with the reference chosen for this one target.
AlignmentResult align_frames(const ImagePyramid& ref, const std::vector<cv::Mat>& ref_depth, const ImagePyramid& target,
                             const Eigen::Matrix3d& K, const Pose& T_target_ref_start,
                             const DirectAlignmentOptions& options);

}  // namespace nb
