#include "infer/loop_closing.h"

#include "infer/depth_map.h"

namespace nb {

std::vector<place::Loop> detect_loops(const KittiSequence& seq, DepthNet& depth, const place::Vocabulary& vocabulary,
                                      const place::LoopDetectorConfig& config, const LoopClosingInput& in,
                                      int* non_metric) {
  place::LoopDetector detector(vocabulary, config, seq.camera(in.camera));
  const size_t n = in.frames > 0 ? std::min(in.frames, seq.size()) : seq.size();
  std::vector<place::Loop> loops;
  int skipped = 0;
  for (size_t t = 0; t < n; ++t) {
    const cv::Mat image = seq.image(in.camera, t, true);
    const cv::Mat depth_map = predict_depth_map(depth, image, in.net_width, in.net_height, in.device);
    const place::FrameDecision d = detector.process(static_cast<int>(t), seq.times()[t], image, depth_map);
    if (!d.loop) continue;
    if (d.loop->metric) {
      loops.push_back(*d.loop);
    } else {
      ++skipped;
    }
  }
  if (non_metric) *non_metric = skipped;
  return loops;
}

void add_loop_edges(posegraph::PoseGraph& graph, const std::vector<place::Loop>& loops, const EdgeNoise& noise) {
  const Mat6 info = noise.information();
  for (const place::Loop& loop : loops) {
    posegraph::Edge e;
    e.from = loop.earlier;
    e.to = loop.later;
    e.T_i_j = loop.T_earlier_later;
    e.information = info;
    e.kind = posegraph::EdgeKind::loop;
    graph.edges.push_back(e);
  }
}

}  // namespace nb
