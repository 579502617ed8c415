// Ray-casting renderer of the synthetic town: one view of a pinhole camera at a map pose, colour and
// ground-truth depth along the optical axis, multithreaded over rows.
#pragma once
#include <vector>

#include <opencv2/core.hpp>

#include "nb/data/pinhole_camera.h"
#include "nb/geometry/se3.h"
#include "nb/synth/world.h"

namespace nb::synth {

struct RenderSettings {
  bool antialias = true;     // at geometric edges: the pixel centre (1/2) and its 4 corners (1/8 each)
  float max_distance = 250;  // along the ray; nothing is drawn beyond (sky colour, depth 0)
  int threads = 1;
};

// Renders `camera` at T_map_cam (camera frame x right, y down, z forward). Pixel (u, v) is centred at
// image coordinates (u, v). bgr: CV_8UC3. depth (optional): CV_32F, z of the surface seen at the pixel
// centre, 0 where nothing is hit. `moving`: extra boxes (moving objects) for this instant.
void render_view(const World& world, const PinholeCamera& camera, const Pose& T_map_cam, const RenderSettings& settings,
                 cv::Mat& bgr, cv::Mat* depth = nullptr, const std::vector<Box>* moving = nullptr);

}  // namespace nb::synth
