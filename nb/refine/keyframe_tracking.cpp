#include "nb/refine/keyframe_tracking.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

#include "nb/base/error.h"
#include "nb/base/parallel_for.h"
#include "nb/base/seconds_since.h"
#include "nb/geometry/so3.h"

namespace nb {
namespace {

// The net's motion T_j_{j-1} for every frame j > 0: the first window edge (j-1, j).
std::vector<Pose> net_steps(const std::vector<WindowEdge>& edges, int n) {
  std::vector<Pose> steps(static_cast<size_t>(n), Pose::Identity());
  std::vector<bool> seen(static_cast<size_t>(n), false);
  for (const WindowEdge& e : edges)
    if (e.to == e.from + 1 && e.to < n && !seen[static_cast<size_t>(e.to)]) {
      steps[static_cast<size_t>(e.to)] = e.T_to_from;
      seen[static_cast<size_t>(e.to)] = true;
    }
  for (int j = 1; j < n; ++j)
    if (!seen[static_cast<size_t>(j)]) fail("track_keyframes: the window edges hold no edge (", j - 1, ", ", j, ")");
  return steps;
}

}  // namespace

std::string KeyframeTrackingOptions::describe() const {
  std::ostringstream s;
  if (motion_rule())
    s << "at " << distance_m << " m or " << angle_deg << " deg of motion";
  else
    s << "every " << every << " frames";
  return s.str();
}

std::vector<int> choose_keyframes(const std::vector<Pose>& steps, const KeyframeTrackingOptions& tracking) {
  const int n = static_cast<int>(steps.size());
  if (n < 2) return {};
  if (!tracking.motion_rule()) {
    if (tracking.every < 1) fail("a key-frame every ", tracking.every, " frames (at least 1)");
    std::vector<int> keyframes;
    for (int kf = 0; kf < n - 1; kf += tracking.every) keyframes.push_back(kf);
    return keyframes;
  }
  if (!(tracking.distance_m >= 0 && tracking.angle_deg >= 0))
    fail("key-frame motion rule: distance ", tracking.distance_m, " m, angle ", tracking.angle_deg,
         " deg (neither may be negative)");
  const double distance = tracking.distance_m > 0 ? tracking.distance_m : HUGE_VAL;
  const double angle = tracking.angle_deg > 0 ? tracking.angle_deg * M_PI / 180 : HUGE_VAL;
  std::vector<int> keyframes{0};
  Pose T_j_kf = Pose::Identity();
  for (int j = 1; j < n - 1; ++j) {
    T_j_kf = steps[static_cast<size_t>(j)] * T_j_kf;
    if (T_j_kf.translation().norm() >= distance || so3::angle(T_j_kf.linear()) >= angle) {
      keyframes.push_back(j);
      T_j_kf = Pose::Identity();
    }
  }
  return keyframes;
}

std::vector<WindowEdge> track_keyframes(const std::vector<WindowEdge>& net_edges,
                                        const std::vector<torch::Tensor>& images, const DepthFunction& depth,
                                        const Eigen::Matrix3d& K, const DirectAlignmentOptions& alignment,
                                        const KeyframeTrackingOptions& tracking, const c10::Device& device,
                                        RefinementTiming* timing) {
  if (tracking.pixels < 1) fail("track_keyframes: ", tracking.pixels, " pixels a level (at least 1)");
  DirectAlignmentOptions options = alignment;
  options.max_pixels = tracking.pixels;
  const int n = static_cast<int>(images.size());
  const std::vector<Pose> steps = net_steps(net_edges, n);
  const std::vector<int> all_keyframes = choose_keyframes(steps, tracking);
  std::vector<WindowEdge> out(static_cast<size_t>(std::max(0, n - 1)));
  const int levels = pyramid_levels(options);
  RefinementTiming t;
  constexpr size_t kChunk = kDepthBatch;  // key-frames per depth-net batch
  for (size_t c0 = 0; c0 < all_keyframes.size(); c0 += kChunk) {
    const std::vector<int> keyframes(
        all_keyframes.begin() + static_cast<long>(c0),
        all_keyframes.begin() + static_cast<long>(std::min(all_keyframes.size(), c0 + kChunk)));
    // Each key-frame's segment runs to the next key-frame (its edge is from this one) or the last frame.
    const auto segment_end = [&](size_t s) {
      return c0 + s + 1 < all_keyframes.size() ? all_keyframes[c0 + s + 1] : n - 1;
    };
    auto t0 = std::chrono::steady_clock::now();
    const std::vector<std::vector<cv::Mat>> depths = depth_pyramids(keyframes, images, depth, device, levels);
    t.depth_s += seconds_since(t0);
    t.depth_frames += keyframes.size();
    t0 = std::chrono::steady_clock::now();
    parallel_for(keyframes.size(), [&](size_t s) {
      const int kf = keyframes[s], last = segment_end(s);
      const AlignmentReference ref = alignment_reference(
          image_pyramid(grey_image(images[static_cast<size_t>(kf)]), levels), depths[s], K, options);
      Pose T_prev_kf = Pose::Identity();
      for (int j = kf + 1; j <= last; ++j) {
        const ImagePyramid target = image_pyramid(grey_image(images[static_cast<size_t>(j)]), levels);
        const Pose start = steps[static_cast<size_t>(j)] * T_prev_kf;
        T_prev_kf = align_frames(ref, target, K, start, options).T_target_ref;
        out[static_cast<size_t>(j - 1)] = WindowEdge{kf, kf, j, T_prev_kf};
      }
    });
    t.align_s += seconds_since(t0);
    t.pairs += static_cast<size_t>(segment_end(keyframes.size() - 1) - keyframes.front());
  }
  if (timing) *timing = t;
  return out;
}

}  // namespace nb
