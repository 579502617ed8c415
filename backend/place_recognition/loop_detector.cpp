#include "backend/place_recognition/loop_detector.h"

#include <algorithm>

#include "nb/base/error.h"
#include "nb/io/atomic_file.h"

namespace nb::place {

LoopDetectorConfig read_loop_detector_config(ConfigReader r) {
  LoopDetectorConfig c;
  if (r.has("orb")) c.orb = read_orb_config(r.child("orb"));
  r.get("direct_index_levels", c.direct_index_levels, 0, 10);
  r.get("max_results", c.max_results, 1, 100000);
  r.get("exclude_recent_frames", c.exclude_recent_frames, 1, 1000000);
  r.get("exclude_recent_seconds", c.exclude_recent_seconds, 0.0, 1e6);
  r.get("min_previous_score", c.min_previous_score, 0.0, 1.0);
  r.get("min_normalised_score", c.min_normalised_score, 0.0, 10.0);
  r.get("island_gap", c.island_gap, 0, 10000);
  r.get("min_island_size", c.min_island_size, 1, 10000);
  r.get("max_island_distance", c.max_island_distance, 0, 10000);
  r.get("max_query_gap", c.max_query_gap, 1, 10000);
  r.get("min_consecutive", c.min_consecutive, 0, 10000);
  r.get("restart_after_loop", c.restart_after_loop);
  r.get("prefer_agreeing_island", c.prefer_agreeing_island);
  r.get("geometric_check", c.geometric_check);
  if (r.has("geometry")) c.geometry = read_geometric_check_config(r.child("geometry"));
  r.get("min_similarity", c.min_similarity, -1.0, 1.0);
  r.finish();
  return c;
}

LoopDetectorConfig load_loop_detector_config(const std::string& yaml_path, const std::vector<std::string>& overrides) {
  YAML::Node root = load_yaml_file(yaml_path);
  for (const std::string& o : overrides) apply_yaml_override(root, o);
  return read_loop_detector_config(ConfigReader(root, yaml_path));
}

const char* status_name(FrameDecision::Status s) {
  switch (s) {
    case FrameDecision::Status::first_frame:
      return "first_frame";
    case FrameDecision::Status::low_previous_score:
      return "low_previous_score";
    case FrameDecision::Status::no_candidates:
      return "no_candidates";
    case FrameDecision::Status::no_island:
      return "no_island";
    case FrameDecision::Status::not_consistent:
      return "not_consistent";
    case FrameDecision::Status::geometry_failed:
      return "geometry_failed";
    case FrameDecision::Status::accepted:
      return "accepted";
  }
  return "?";
}

LoopDetector::LoopDetector(const Vocabulary& vocabulary, const LoopDetectorConfig& config, const PinholeCamera& camera)
    : vocabulary_(&vocabulary),
      config_(config),
      camera_(camera),
      extractor_(config.orb),
      database_(std::in_place, vocabulary, config.direct_index_levels),
      consistency_(config.max_query_gap, config.max_island_distance) {
  if (vocabulary.empty()) fail("loop detector: empty vocabulary");
  if (vocabulary.scoring() == Scoring::kl)
    fail("loop detector: the KL scoring is a divergence and cannot be normalised; use a similarity scoring");
}

LoopDetector::LoopDetector(int descriptor_size, const LoopDetectorConfig& config, const PinholeCamera& camera)
    : vocabulary_(nullptr),
      config_(config),
      camera_(camera),
      extractor_(config.orb),
      index_(std::in_place, descriptor_size),
      consistency_(config.max_query_gap, config.max_island_distance) {}

std::vector<float> sample_depth(const cv::Mat& depth, const std::vector<cv::Point2f>& points) {
  std::vector<float> d;
  d.reserve(points.size());
  for (const cv::Point2f& p : points)
    d.push_back(
        depth.at<float>(cvRound(std::min<float>(p.y, depth.rows - 1)), cvRound(std::min<float>(p.x, depth.cols - 1))));
  return d;
}

FrameDecision LoopDetector::process(int frame, double time, const cv::Mat& image, const cv::Mat& depth) {
  const OrbFeatures features = extractor_.extract(image);
  std::vector<float> kp_depth;
  if (!depth.empty()) {
    if (depth.type() != CV_32F || depth.size() != image.size())
      fail("loop detector: depth must be CV_32F with the image size (frame ", frame, ")");
    std::vector<cv::Point2f> points;
    cv::KeyPoint::convert(features.keypoints, points);
    kp_depth = sample_depth(depth, points);
  }
  return process(frame, time, features, kp_depth);
}

int64_t LoopDetector::newest_candidate(int frame, double time) const {
  // Entries are in increasing frame (and time) order: the last one far enough back in both.
  const auto it = std::partition_point(frames_.begin(), frames_.end(), [&](const Stored& s) {
    return s.frame <= frame - config_.exclude_recent_frames && s.time <= time - config_.exclude_recent_seconds;
  });
  return static_cast<int64_t>(it - frames_.begin()) - 1;
}

uint32_t LoopDetector::entry_of(int frame) const {
  const auto it =
      std::lower_bound(frames_.begin(), frames_.end(), frame, [](const Stored& s, int f) { return s.frame < f; });
  return static_cast<uint32_t>(it - frames_.begin());
}

FrameDecision::Status LoopDetector::verify(int frame, const Island& island, const OrbFeatures& features,
                                           const FeatureVector& direct, FrameDecision& d) const {
  const uint32_t entry = entry_of(island.best);
  const Stored& e = frames_[entry];
  Loop loop;
  loop.earlier = e.frame, loop.later = frame, loop.score = island.best_score;
  if (config_.geometric_check) {
    std::vector<cv::Point2f> points;
    for (const cv::KeyPoint& kp : features.keypoints) points.push_back(kp.pt);
    const auto& g = config_.geometry;
    const std::vector<Match> matches =
        learned() ? match_brute_force(e.descriptors, features.descriptors, g.max_hamming, g.ratio)
                  : match_guided(database_->direct_index(entry), e.descriptors, direct, features.descriptors,
                                 g.max_hamming, g.ratio);
    const std::vector<float> depth = !e.depth.empty() || !depth_source_ ? e.depth : depth_source_(e.frame, e.points);
    if (depth.size() != e.depth.size() && depth.size() != e.points.size())
      fail("loop detector: the depth source gave ", depth.size(), " depths for ", e.points.size(), " points (frame ",
           e.frame, ")");
    const GeometricResult r = depth.empty() ? verify_essential(e.points, points, matches, camera_, g)
                                            : verify_pnp(e.points, depth, points, matches, camera_, g);
    d.inliers = loop.inliers = r.inliers;
    loop.T_earlier_later = r.T_a_b;
    loop.metric = r.metric;
    if (!r.accepted) return FrameDecision::Status::geometry_failed;
  }
  d.loop = loop;
  return FrameDecision::Status::accepted;
}

FrameDecision::Status LoopDetector::candidates(const BowVector& bow, const std::vector<float>& descriptor,
                                               int64_t newest, std::vector<Candidate>& out) const {
  using Status = FrameDecision::Status;
  if (learned()) {
    if (newest < 0) return Status::no_candidates;
    for (const QueryResult& r : index_->query(descriptor, config_.max_results, newest))
      if (r.score >= config_.min_similarity) out.push_back({frames_[r.id].frame, r.score});
    return out.empty() ? Status::no_candidates : Status::no_island;
  }
  const double ns = vocabulary_->score(bow, previous_);
  if (ns < config_.min_previous_score) return Status::low_previous_score;
  if (newest < 0) return Status::no_candidates;
  for (const QueryResult& r : database_->query(bow, config_.max_results, newest))
    if (r.score / ns >= config_.min_normalised_score) out.push_back({frames_[r.id].frame, r.score / ns});
  return out.empty() ? Status::no_candidates : Status::no_island;
}

FrameDecision LoopDetector::process(int frame, double time, const OrbFeatures& features,
                                    const std::vector<float>& depth, const std::vector<float>& descriptor) {
  using Status = FrameDecision::Status;
  if (!frames_.empty() && frame <= frames_.back().frame)
    fail("loop detector: frame ", frame, " does not follow frame ", frames_.back().frame);
  if (!depth.empty() && depth.size() != features.keypoints.size())
    fail("loop detector: ", depth.size(), " depths for ", features.keypoints.size(), " keypoints (frame ", frame, ")");
  if (learned() == descriptor.empty())
    fail("loop detector: frame ", frame,
         learned() ? " has no global descriptor (a learned detector needs one)"
                   : " has a global descriptor, but this detector uses a vocabulary");
  BowVector bow;
  FeatureVector direct;
  if (!learned()) vocabulary_->transform(features.descriptors, bow, direct, config_.direct_index_levels);

  FrameDecision d;
  if (has_previous_) {
    std::vector<Candidate> found;
    d.status = candidates(bow, descriptor, newest_candidate(frame, time), found);
    const std::vector<Island> islands = group_islands(found, config_.island_gap, config_.min_island_size);
    std::optional<Island> best = best_island(islands);
    if (config_.prefer_agreeing_island) {
      std::vector<Island> agreeing;
      for (const Island& island : islands)
        if (consistency_.agrees(frame, island)) agreeing.push_back(island);
      if (!agreeing.empty()) best = best_island(agreeing);
    }
    if (!found.empty() && best) {
      d.consecutive = consistency_.update(frame, *best);
      d.candidate = best->best;
      d.score = best->best_score;
      d.status = d.consecutive - 1 < config_.min_consecutive ? Status::not_consistent
                                                             : verify(frame, *best, features, direct, d);
      if (d.status == Status::accepted && config_.restart_after_loop) consistency_.reset();
    }
  }
  Stored s{frame, time, {}, features.descriptors, depth};
  for (const cv::KeyPoint& kp : features.keypoints) s.points.push_back(kp.pt);
  frames_.push_back(std::move(s));
  if (learned()) {
    index_->add(descriptor);
  } else {
    database_->add(bow, direct);
    previous_ = std::move(bow);
  }
  has_previous_ = true;
  return d;
}

void write_loops(const std::string& path, const std::vector<Loop>& loops) {
  write_file_atomic(path, [&](std::ostream& os) {
    for (const auto& l : loops) os << l.earlier << ' ' << l.later << ' ' << l.score << ' ' << l.inliers << '\n';
  });
}

}  // namespace nb::place
