// How predicted per-frame motion follows the truth: least-squares fits of predicted against true forward
// motion and yaw, so a net that predicts the training mean speed whatever the images show (slope ~0 about
// the mean, correlation ~0) is told apart from one that is only mis-scaled (slope != 1, correlation ~1).
#pragma once
#include <vector>

#include "nb/geometry/se3.h"

namespace nb {

// Running sums of (truth x, prediction y) pairs.
class LinearFit {
 public:
  void add(double x, double y);
  size_t count() const { return n_; }
  // About the means (ordinary least squares, Pearson correlation): 0 when y ignores x.
  double slope() const;
  double correlation() const;
  // Through the origin (y = s x; the uncentred correlation), for quantities whose mean is 0 (yaw).
  double slope_through_origin() const;
  double correlation_through_origin() const;
  double mean_ratio() const;  // mean y / mean x

 private:
  size_t n_ = 0;
  double sx_ = 0, sy_ = 0, sxx_ = 0, syy_ = 0, sxy_ = 0;
};

struct MotionProbe {
  LinearFit forward;  // z translation of T_prev_next (metres per frame)
  LinearFit yaw;      // rotation about the camera's y axis of T_prev_next (radians per frame)
};

// Fits over consecutive frames of two trajectories T_world_cam of equal length.
MotionProbe motion_probe(const std::vector<Pose>& gt, const std::vector<Pose>& est);

}  // namespace nb
