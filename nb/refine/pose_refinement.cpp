#include "nb/refine/pose_refinement.h"

#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <map>
#include <set>

#include "nb/base/error.h"
#include "nb/base/parallel_for.h"
#include "nb/base/seconds_since.h"
#include "nb/geometry/euler.h"
#include "nb/refine/adam_refinement.h"
#include "nb/torch/geometry.h"

namespace nb {
namespace {

// One frame as the alignment sees it: its grey pyramid and, where it starts an edge, its depth pyramid.
struct AlignmentFrame {
  ImagePyramid image;
  std::vector<cv::Mat> depth;
};

Eigen::Matrix3d to_matrix3d(const torch::Tensor& K) {
  const auto c = K.to(torch::kCPU, torch::kFloat64).contiguous();
  Eigen::Matrix3d M;
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k) M(r, k) = c.data_ptr<double>()[r * 3 + k];
  return M;
}

void add_depths(const std::vector<int>& frames, const std::vector<torch::Tensor>& images, const DepthFunction& depth,
                const c10::Device& device, int levels, std::map<int, AlignmentFrame>& out) {
  std::vector<std::vector<cv::Mat>> d = depth_pyramids(frames, images, depth, device, levels);
  for (size_t k = 0; k < frames.size(); ++k) out[frames[k]].depth = std::move(d[k]);
}

}  // namespace

int pyramid_levels(const DirectAlignmentOptions& o) { return *std::max_element(o.levels.begin(), o.levels.end()) + 1; }

std::vector<std::vector<cv::Mat>> depth_pyramids(const std::vector<int>& frames,
                                                 const std::vector<torch::Tensor>& images, const DepthFunction& depth,
                                                 const c10::Device& device, int levels) {
  torch::NoGradGuard no_grad;
  std::vector<std::vector<cv::Mat>> out;
  for (size_t k0 = 0; k0 < frames.size(); k0 += kDepthBatch) {
    const size_t k1 = std::min(frames.size(), k0 + kDepthBatch);
    std::vector<torch::Tensor> batch;
    for (size_t k = k0; k < k1; ++k) batch.push_back(images.at(static_cast<size_t>(frames[k])));
    const auto d = depth(torch::stack(batch).to(device)).to(torch::kCPU, torch::kFloat32);
    for (size_t k = k0; k < k1; ++k) out.push_back(depth_pyramid(depth_image(d[static_cast<int64_t>(k - k0)]), levels));
  }
  return out;
}

cv::Mat grey_image(const torch::Tensor& rgb) {
  if (rgb.dim() != 3 || rgb.size(0) != 3) fail("grey_image: expected [3, H, W], got ", rgb.sizes());
  const auto weights = torch::tensor({0.299f, 0.587f, 0.114f}).view({3, 1, 1});
  const auto grey = (rgb.to(torch::kCPU, torch::kFloat32) * weights).sum(0).contiguous();
  return cv::Mat(static_cast<int>(grey.size(0)), static_cast<int>(grey.size(1)), CV_32F, grey.data_ptr<float>())
      .clone();
}

cv::Mat depth_image(const torch::Tensor& depth) {
  const auto d = depth.to(torch::kCPU, torch::kFloat32).reshape({depth.size(-2), depth.size(-1)}).contiguous();
  return cv::Mat(static_cast<int>(d.size(0)), static_cast<int>(d.size(1)), CV_32F, d.data_ptr<float>()).clone();
}

std::vector<WindowEdge> refine_window_edges(const std::vector<WindowEdge>& edges,
                                            const std::vector<torch::Tensor>& images, const DepthFunction& depth,
                                            const Eigen::Matrix3d& K, const DirectAlignmentOptions& options,
                                            const c10::Device& device, RefinementTiming* timing) {
  if (options.levels.empty() || options.iterations <= 0) return edges;
  const int levels = pyramid_levels(options);
  std::map<std::pair<int, int>, size_t> index;
  std::vector<std::pair<int, int>> pairs;
  std::vector<Pose> refined;
  for (const WindowEdge& e : edges)
    if (index.emplace(std::pair{e.from, e.to}, pairs.size()).second) {
      pairs.emplace_back(e.from, e.to);
      refined.push_back(e.T_to_from);  // the start
    }
  RefinementTiming t;
  t.pairs = pairs.size();
  // Chunks of pairs in order of first appearance; a frame is held from its first chunk to its last.
  constexpr size_t kChunk = 64;
  std::map<int, size_t> last_chunk;
  for (size_t p = 0; p < pairs.size(); ++p) last_chunk[pairs[p].first] = last_chunk[pairs[p].second] = p / kChunk;
  std::map<int, AlignmentFrame> held;
  for (size_t c0 = 0; c0 < pairs.size(); c0 += kChunk) {
    const size_t c1 = std::min(pairs.size(), c0 + kChunk);
    std::set<int> needed;
    for (size_t p = c0; p < c1; ++p) needed.insert({pairs[p].first, pairs[p].second});
    std::map<int, AlignmentFrame> frames;
    for (const int f : needed) {
      auto it = held.find(f);
      frames[f] = it != held.end() ? std::move(it->second) : AlignmentFrame{};
      if (it != held.end()) held.erase(it);
    }
    std::vector<int> depth_todo;
    for (size_t p = c0; p < c1; ++p)
      if (frames[pairs[p].first].depth.empty()) depth_todo.push_back(pairs[p].first);
    std::sort(depth_todo.begin(), depth_todo.end());
    depth_todo.erase(std::unique(depth_todo.begin(), depth_todo.end()), depth_todo.end());
    auto t0 = std::chrono::steady_clock::now();
    add_depths(depth_todo, images, depth, device, levels, frames);
    t.depth_s += seconds_since(t0);
    t.depth_frames += depth_todo.size();
    t0 = std::chrono::steady_clock::now();
    std::vector<std::pair<int, AlignmentFrame*>> pyramid_todo;
    for (auto& [f, frame] : frames)
      if (frame.image.intensity.empty()) pyramid_todo.emplace_back(f, &frame);
    parallel_for(pyramid_todo.size(), [&](size_t k) {
      pyramid_todo[k].second->image =
          image_pyramid(grey_image(images.at(static_cast<size_t>(pyramid_todo[k].first))), levels);
    });
    parallel_for(c1 - c0, [&](size_t k) {
      const auto [from, to] = pairs[c0 + k];
      const AlignmentFrame &ref = frames.at(from), &target = frames.at(to);
      refined[c0 + k] = align_frames(ref.image, ref.depth, target.image, K, refined[c0 + k], options).T_target_ref;
    });
    t.align_s += seconds_since(t0);
    for (auto& [f, frame] : frames)
      if (last_chunk.at(f) > c0 / kChunk) held[f] = std::move(frame);
  }
  std::vector<WindowEdge> out = edges;
  for (WindowEdge& e : out) e.T_to_from = refined[index.at({e.from, e.to})];
  if (timing) *timing = t;
  return out;
}

PoseFunction refined_pose_function(PoseFunction net, DepthFunction depth, torch::Tensor K,
                                   const WindowLossOptions& loss, const PoseRefinementOptions& options) {
  if (!options.enabled()) return net;
  check_refinement_method(options.method, "refined_pose_function");
  if (options.method == "adam")
    return [net = std::move(net), depth = std::move(depth), K = std::move(K), loss, options](const torch::Tensor& x) {
      const int64_t B = x.size(0), C = x.size(1), H = x.size(2), W = x.size(3), N = C / 3;
      const auto poses = net(x);
      const auto frames = x.view({B, N, 3, H, W});
      const auto d = depth(frames.reshape({B * N, 3, H, W})).view({B, N, 1, H, W});
      const auto Kb = K.to(x.device(), x.scalar_type()).unsqueeze(0).expand({B, 3, 3}).contiguous();
      return adam_refined_poses(frames, Kb, d, poses, loss, options);
    };
  return
      [net = std::move(net), depth = std::move(depth), K = std::move(K), o = options.direct()](const torch::Tensor& x) {
        torch::NoGradGuard no_grad;
        const int64_t B = x.size(0), C = x.size(1), H = x.size(2), W = x.size(3), N = C / 3;
        const auto views = x.reshape({B * N, 3, H, W});
        return direct_refined_poses(views.view({B, N, 3, H, W}), depth(views).view({B, N, 1, H, W}), net(x), K, o);
      };
}

torch::Tensor direct_refined_poses(const torch::Tensor& frames, const torch::Tensor& depth, const torch::Tensor& poses,
                                   const torch::Tensor& K, const DirectAlignmentOptions& o) {
  torch::NoGradGuard no_grad;
  const int64_t B = frames.size(0), N = frames.size(1), E = poses.size(1);
  if (frames.dim() != 5 || depth.dim() != 5 || depth.size(0) != B || depth.size(1) != N || poses.dim() != 3 ||
      poses.size(0) != B || E != N * (N - 1) || depth.size(3) != frames.size(3) || depth.size(4) != frames.size(4) ||
      !(K.dim() == 2 || (K.dim() == 3 && K.size(0) == B)))
    fail("direct_refined_poses: frames ", frames.sizes(), ", depth ", depth.sizes(), ", poses ", poses.sizes(), ", K ",
         K.sizes(), " do not describe one batch of windows");
  const auto edges = pose_edges(static_cast<int>(N));
  const auto views = frames.reshape({B * N, 3, frames.size(3), frames.size(4)});
  const auto d = depth.reshape({B * N, 1, depth.size(3), depth.size(4)}).to(torch::kCPU, torch::kFloat32);
  std::vector<Eigen::Matrix3d> Ks;
  for (int64_t b = 0; b < B; ++b) Ks.push_back(to_matrix3d(K.dim() == 2 ? K : K[b]));
  const int levels = pyramid_levels(o);
  std::vector<AlignmentFrame> views_seen(static_cast<size_t>(B * N));
  parallel_for(views_seen.size(), [&](size_t k) {
    views_seen[k].image = image_pyramid(grey_image(views[static_cast<int64_t>(k)]), levels);
    views_seen[k].depth = depth_pyramid(depth_image(d[static_cast<int64_t>(k)]), levels);
  });
  const auto T = torch_geo::pose_vec_to_matrix(poses.reshape({B * E, 6})).to(torch::kCPU, torch::kFloat64);
  auto out = torch::empty({B * E, 6}, torch::kFloat64);
  parallel_for(static_cast<size_t>(B * E), [&](size_t k) {
    const size_t b = k / static_cast<size_t>(E);
    const auto [i, j] = edges[k % static_cast<size_t>(E)];
    const AlignmentFrame &ref = views_seen[b * N + i], &target = views_seen[b * N + j];
    const Pose P =
        align_frames(ref.image, ref.depth, target.image, Ks[b], tensor_to_pose(T[static_cast<int64_t>(k)]), o)
            .T_target_ref;
    const Eigen::Vector3d t = P.translation(), e = rotation_to_euler(P.linear());
    double* row = out[static_cast<int64_t>(k)].data_ptr<double>();
    for (int c = 0; c < 3; ++c) row[c] = t[c], row[3 + c] = e[c];
  });
  return out.view({B, E, 6}).to(poses.device(), poses.scalar_type());
}

}  // namespace nb
