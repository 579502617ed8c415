#include "infer/loop_closing.h"

#include <chrono>
#include <map>
#include <optional>

#include "nb/app/progress_bar.h"
#include "nb/base/error.h"
#include "nb/base/seconds_since.h"

namespace nb {

LoopEdgeSource parse_loop_edge_source(const std::string& name) {
  if (name == "crossed") return LoopEdgeSource::crossed;
  if (name == "pnp") return LoopEdgeSource::pnp;
  if (name == "both") return LoopEdgeSource::both;
  if (name == "refined") return LoopEdgeSource::refined;
  fail("unknown loop edge source '", name, "' (crossed | pnp | both | refined)");
}

LoopSource parse_loop_source(const std::string& name) {
  if (name == "bow") return LoopSource::bow;
  if (name == "learned") return LoopSource::learned;
  if (name == "both") return LoopSource::both;
  fail("unknown place recognition '", name, "' (bow | learned | both)");
}

const char* loop_source_name(LoopSource source) {
  switch (source) {
    case LoopSource::bow:
      return "bow";
    case LoopSource::learned:
      return "learned";
    case LoopSource::both:
      return "both";
  }
  return "?";
}

namespace {

// The detectors `recognition` asks for, the bag of words first.
std::vector<place::LoopDetector> loop_detectors(const PlaceRecognition& recognition, size_t frames,
                                                const place::LoopDetectorConfig& config, const PinholeCamera& camera) {
  std::vector<place::LoopDetector> detectors;
  if (recognition.source != LoopSource::learned) {
    if (!recognition.vocabulary) fail("loop detection by bag of words needs a vocabulary (--vocab)");
    detectors.emplace_back(*recognition.vocabulary, config, camera);
  }
  if (recognition.source != LoopSource::bow) {
    const auto* d = recognition.descriptors;
    if (!d || d->size() < frames || d->empty() || d->front().empty())
      fail("learned loop detection needs a global descriptor for each of the ", frames, " frames");
    detectors.emplace_back(static_cast<int>(d->front().size()), config, camera);
  }
  return detectors;
}

}  // namespace

LoopDetection detect_loops(const KittiSequence& seq, const DepthFunction* depth, const PlaceRecognition& recognition,
                           const place::LoopDetectorConfig& config, const LoopClosingInput& in) {
  const size_t n = in.frames > 0 ? std::min(in.frames, seq.size()) : seq.size();
  std::vector<place::LoopDetector> detectors = loop_detectors(recognition, n, config, seq.camera(in.camera));
  LoopDetection out;
  std::map<int, cv::Mat> depth_maps;  // a candidate is usually checked on several consecutive queries
  if (depth) {
    for (place::LoopDetector& detector : detectors)
      detector.set_depth_source([&](int frame, const std::vector<cv::Point2f>& points) {
        auto it = depth_maps.find(frame);
        if (it == depth_maps.end()) {
          const auto clock = std::chrono::steady_clock::now();
          const cv::Mat image = seq.image(in.camera, static_cast<size_t>(frame), true);
          it =
              depth_maps.emplace(frame, predict_depth_map(*depth, image, in.net_width, in.net_height, in.device)).first;
          ++out.depth_frames;
          out.check_depth_s += seconds_since(clock);
        }
        return place::sample_depth(it->second, points);
      });
  }
  const std::vector<float> no_descriptor;
  ProgressBar bar("loop detection", static_cast<long long>(n), 0, in.progress);
  for (size_t t = 0; t < n; ++t) {
    bar.update(static_cast<long long>(t + 1));  // values would make a line per frame on a pipe
    auto clock = std::chrono::steady_clock::now();
    const cv::Mat image = seq.image(in.camera, t, true);
    out.read_s += seconds_since(clock);
    clock = std::chrono::steady_clock::now();
    const place::OrbFeatures features = detectors.front().extractor().extract(image);
    out.features_s += seconds_since(clock);
    std::optional<place::Loop> loop;  // the first detector's usable loop
    bool non_metric = false;
    for (place::LoopDetector& detector : detectors) {
      const double depth_before = out.check_depth_s;
      clock = std::chrono::steady_clock::now();
      const place::FrameDecision d =
          detector.process(static_cast<int>(t), seq.times()[t], features, {},
                           detector.learned() ? (*recognition.descriptors)[t] : no_descriptor);
      (detector.learned() ? out.learned_s : out.bow_s) += seconds_since(clock) - (out.check_depth_s - depth_before);
      if (!d.loop) continue;
      if (depth && !d.loop->metric) {  // the edges need the metric pose
        non_metric = true;
        continue;
      }
      ++(detector.learned() ? out.learned_loops : out.bow_loops);
      if (!loop) loop = d.loop;
    }
    if (!loop) {
      out.non_metric += non_metric;
      continue;
    }
    // One revisit, one loop every min_consecutive + 1 frames, whichever detector accepted it.
    if (config.restart_after_loop)
      for (place::LoopDetector& detector : detectors) detector.restart_run();
    out.loops.push_back(*loop);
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
