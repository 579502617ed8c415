#include "nb/refine/keyframe_tracking.h"

#include <algorithm>
#include <chrono>
#include <map>

#include "nb/base/error.h"
#include "nb/base/parallel_for.h"
#include "nb/base/seconds_since.h"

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

std::vector<WindowEdge> track_keyframes(const std::vector<WindowEdge>& net_edges, const std::vector<torch::Tensor>& images,
                                        const DepthFunction& depth, const Eigen::Matrix3d& K,
                                        const DirectAlignmentOptions& alignment, const KeyframeTrackingOptions& tracking,
                                        const c10::Device& device, RefinementTiming* timing) {
  const int every = tracking.every;
  if (every < 1 || tracking.pixels < 1)
    fail("track_keyframes: a key-frame every ", every, " frames, ", tracking.pixels, " pixels (both must be at least 1)");
  DirectAlignmentOptions options = alignment;
  options.max_pixels = tracking.pixels;
  const int n = static_cast<int>(images.size());
  const std::vector<Pose> steps = net_steps(net_edges, n);
  std::vector<WindowEdge> out(static_cast<size_t>(std::max(0, n - 1)));
  const int levels = pyramid_levels(options);
  RefinementTiming t;
  constexpr int kChunk = 16;  // key-frames per depth-net batch
  for (int kf0 = 0; kf0 < n - 1; kf0 += kChunk * every) {
    std::vector<int> keyframes;
    for (int kf = kf0; kf < std::min(n - 1, kf0 + kChunk * every); kf += every) keyframes.push_back(kf);
    auto t0 = std::chrono::steady_clock::now();
    const std::vector<std::vector<cv::Mat>> depths = depth_pyramids(keyframes, images, depth, device, levels);
    t.depth_s += seconds_since(t0);
    t.depth_frames += keyframes.size();
    t0 = std::chrono::steady_clock::now();
    parallel_for(keyframes.size(), [&](size_t s) {
      const int kf = keyframes[s], last = std::min(n - 1, kf + every);
      const ImagePyramid ref = image_pyramid(grey_image(images[static_cast<size_t>(kf)]), levels);
      Pose T_prev_kf = Pose::Identity();
      for (int j = kf + 1; j <= last; ++j) {
        const ImagePyramid target = image_pyramid(grey_image(images[static_cast<size_t>(j)]), levels);
        const Pose start = steps[static_cast<size_t>(j)] * T_prev_kf;
        T_prev_kf = align_frames(ref, depths[s], target, K, start, options).T_target_ref;
        out[static_cast<size_t>(j - 1)] = WindowEdge{kf, kf, j, T_prev_kf};
      }
    });
    t.align_s += seconds_since(t0);
    t.pairs += static_cast<size_t>(std::min(n - 1, kf0 + kChunk * every) - kf0);
  }
  if (timing) *timing = t;
  return out;
}

}  // namespace nb
