#include "train/edge_calibration.h"

#include <cmath>

#include "nb/base/error.h"
#include "nb/eval/loop_truth.h"
#include "nb/torch/window_dataset.h"

namespace nb {
namespace {

// Sum of squared residuals per axis, log(T_to_from^-1 T_to_from_true).
void accumulate(const std::vector<WindowEdge>& edges, const std::vector<Pose>& T_world_cam, Vec6& sum_sq, size_t& count,
                bool loop_edges_only) {
  for (const WindowEdge& e : edges) {
    if (loop_edges_only && !joins_crossed_places(e)) continue;
    const Pose truth = T_world_cam[static_cast<size_t>(e.to)].inverse() * T_world_cam[static_cast<size_t>(e.from)];
    sum_sq += se3::log(e.T_to_from.inverse() * truth).cwiseAbs2();
    ++count;
  }
}

}  // namespace

EdgeSigmas calibrate_edge_sigmas(const SequencePoseFunction& net_for,
                                 const std::vector<const KittiSequence*>& sequences, const CalibrationInput& in) {
  Vec6 local_sq = Vec6::Zero(), loop_sq = Vec6::Zero();
  EdgeSigmas s;
  for (const KittiSequence* seq : sequences) {
    if (!seq->has_poses()) fail("calibration sequence ", seq->dir(), " has no ground-truth poses");
    // Window edges of the first max_frames frames; revisits from the whole sequence (a route's first
    // frames seldom hold one).
    const size_t all = seq->size(), n = std::min(all, in.max_frames);
    const std::vector<Pose> T_world_cam(seq->poses().begin(), seq->poses().begin() + static_cast<long>(all));
    const std::vector<torch::Tensor> images = sequence_tensors(*seq, in.camera, all, in.width, in.height);
    const PoseFunction net = net_for(*seq);
    accumulate(predict_window_edges(net, consecutive_windows(static_cast<int>(n), in.window), images, in.device),
               T_world_cam, local_sq, s.local_edges, false);
    const std::vector<LoopPair> pairs = find_loop_pairs(T_world_cam);
    std::vector<std::vector<int>> windows;
    const size_t stride = std::max<size_t>(1, pairs.size() / std::max<size_t>(1, in.max_loops));
    for (size_t k = 0; k < pairs.size(); k += stride)
      for (const auto& w : crossed_windows(static_cast<int>(pairs[k].i), static_cast<int>(pairs[k].j), in.window))
        windows.push_back(w);
    if (!windows.empty())
      accumulate(predict_window_edges(net, windows, images, in.device), T_world_cam, loop_sq, s.loop_edges, true);
  }
  if (s.local_edges == 0) fail("calibration: no window edges (sequences shorter than a window?)");
  s.local = (local_sq / static_cast<double>(s.local_edges)).cwiseSqrt();
  // Zero loop sigmas would be refused by nb_infer only after the export: refused here, where the cause is.
  if (s.loop_edges == 0)
    fail(
        "calibration: the training sequences have no ground-truth revisits, so no loop edges to calibrate "
        "(export without --calibrate; nb_infer --information sigmas or identity)");
  s.loop = (loop_sq / static_cast<double>(s.loop_edges)).cwiseSqrt();
  return s;
}

}  // namespace nb
