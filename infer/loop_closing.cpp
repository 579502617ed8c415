#include "infer/loop_closing.h"

#include <map>

#include "nb/app/progress_bar.h"
#include "nb/base/error.h"

namespace nb {

LoopEdgeSource parse_loop_edge_source(const std::string& name) {
  if (name == "crossed") return LoopEdgeSource::crossed;
  if (name == "pnp") return LoopEdgeSource::pnp;
  if (name == "both") return LoopEdgeSource::both;
  if (name == "refined") return LoopEdgeSource::refined;
  fail("unknown loop edge source '", name, "' (crossed | pnp | both | refined)");
}

LoopDetection detect_loops(const KittiSequence& seq, const DepthFunction* depth, const place::Vocabulary& vocabulary,
                           const place::LoopDetectorConfig& config, const LoopClosingInput& in) {
  place::LoopDetector detector(vocabulary, config, seq.camera(in.camera));
  LoopDetection out;
  std::map<int, cv::Mat> depth_maps;  // a candidate is usually checked on several consecutive queries
  if (depth) {
    detector.set_depth_source([&](int frame, const std::vector<cv::Point2f>& points) {
      auto it = depth_maps.find(frame);
      if (it == depth_maps.end()) {
        const cv::Mat image = seq.image(in.camera, static_cast<size_t>(frame), true);
        it = depth_maps.emplace(frame, predict_depth_map(*depth, image, in.net_width, in.net_height, in.device)).first;
        ++out.depth_frames;
      }
      return place::sample_depth(it->second, points);
    });
  }
  const size_t n = in.frames > 0 ? std::min(in.frames, seq.size()) : seq.size();
  ProgressBar bar("loop detection", static_cast<long long>(n), 0, in.progress);
  for (size_t t = 0; t < n; ++t) {
    bar.update(static_cast<long long>(t + 1));  // values would make a line per frame on a pipe
    const place::FrameDecision d = detector.process(static_cast<int>(t), seq.times()[t], seq.image(in.camera, t, true));
    if (!d.loop) continue;
    if (depth && !d.loop->metric) {
      ++out.non_metric;
      continue;
    }
    out.loops.push_back(*d.loop);
  }
  bar.finish();
  return out;
}

posegraph::Edge pnp_loop_edge(const place::Loop& loop, const Mat6& information) {
  posegraph::Edge e;
  e.from = loop.earlier;
  e.to = loop.later;
  e.T_from_to = loop.T_earlier_later;
  e.information = information;
  e.kind = posegraph::EdgeKind::loop;
  return e;
}

}  // namespace nb
