// PNG plots of an evaluation (OpenCV drawing): top view (x-z) of estimate vs ground truth, and the
// KITTI segment errors against segment length.
#pragma once
#include <string>

#include "nb/eval/odometry_metrics.h"

namespace nb {

// Top view of m.gt_positions and m.est_positions (x right, z up), legend and a metre scale bar.
void plot_top_view(const std::string& png_path, const OdometryMetrics& m, const std::string& title);
// Two panels: translation error (%) and rotation error (deg/100 m) for each segment length.
void plot_segment_errors(const std::string& png_path, const OdometryMetrics& m, const std::string& title);

}  // namespace nb
