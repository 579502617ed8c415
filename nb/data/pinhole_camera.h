// Pinhole intrinsics of one camera at one image size, and their rescaling for a resized image.
#pragma once
#include <Eigen/Core>

namespace nb {

struct PinholeCamera {
  double fx = 0, fy = 0, cx = 0, cy = 0;
  int width = 0, height = 0;

  Eigen::Matrix3d K() const;
  // Intrinsics for the image resized to (w, h): fx, cx scale with w/width, fy, cy with h/height
  // (the pixel-corner convention Monodepth2 and SfMLearner use).
  PinholeCamera resized(int w, int h) const;
};

}  // namespace nb
