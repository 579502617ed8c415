// Loop detection on synthetic sequences with ground truth (nb_synth): a vocabulary trained on one town-drive
// must find most revisits of another drive with no false loop, and the PnP check with depth must recover
// the ground-truth relative pose. Also: configs/loops.yaml is the documented default.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "backend/place_recognition/loop_detector.h"
#include "backend/place_recognition/loop_evaluation.h"
#include "nb/base/error.h"
#include "nb/eval/loop_truth.h"
#include "nb/geometry/so3.h"
#include "support/test_data.h"

#if __has_include("nb/synth/synth_scene.h")
#include "nb/synth/synth_scene.h"
#define NB_PLACE_HAVE_SYNTH 1
#endif

namespace nb::place {
namespace {

TEST(LoopDetectorConfig, YamlFileIsTheBuiltInDefault) {
  const std::string path =
      std::string(__FILE__).substr(0, std::string(__FILE__).rfind("/tests/")) + "/configs/loops.yaml";
  const LoopDetectorConfig file = load_loop_detector_config(path), built_in;
  EXPECT_EQ(file.orb.features, built_in.orb.features);
  EXPECT_EQ(file.orb.levels, built_in.orb.levels);
  EXPECT_EQ(file.orb.grid_cols, built_in.orb.grid_cols);
  EXPECT_EQ(file.exclude_recent_frames, built_in.exclude_recent_frames);
  EXPECT_EQ(file.min_normalised_score, built_in.min_normalised_score);
  EXPECT_EQ(file.min_consecutive, built_in.min_consecutive);
  EXPECT_EQ(file.restart_after_loop, built_in.restart_after_loop);
  EXPECT_EQ(file.geometry.min_inliers, built_in.geometry.min_inliers);
  EXPECT_EQ(file.geometry.essential_threshold_px, built_in.geometry.essential_threshold_px);
  // Unknown keys and values out of range are errors that name the key.
  YAML::Node bad = load_yaml_file(path);
  bad["geometry"]["min_inlier"] = 3;
  try {
    read_loop_detector_config(ConfigReader(bad, "bad.yaml"));
    ADD_FAILURE() << "unknown key accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("min_inlier"), std::string::npos) << e.what();
  }
  EXPECT_THROW(load_loop_detector_config(path, {"min_consecutive=-1"}), Error);
}

#ifdef NB_PLACE_HAVE_SYNTH

// Rendered in memory (no files): a training drive through one town, and a loop drive through another
// that comes back to its start (seed 6, 8-15 m/s: revisits from frame ~200 on).
struct SynthLoops {
  Vocabulary vocabulary;
  PinholeCamera camera;
  std::vector<Pose> poses;  // T_world_cam of the loop drive
  std::vector<LoopPair> truth;
  std::vector<OrbFeatures> features;
  std::vector<std::vector<float>> depth;  // per keypoint
};

const SynthLoops& synth_loops() {
  static const SynthLoops s = [] {
    SynthLoops d;
    const OrbExtractor orb{OrbConfig{}};
    synth::SynthOptions o;
    o.antialias = false;
    o.route = synth::RouteKind::open, o.frames = 100, o.seed = 11;
    const synth::SynthScene training(o);
    std::vector<std::vector<Descriptor>> images;
    cv::Mat bgr, depth;
    for (size_t f = 0; f < training.frames(); ++f) {
      training.render(f, 2, bgr, nullptr, 2);
      images.push_back(orb.extract(bgr).descriptors);
    }
    VocabularyParams p;
    p.k = 10, p.L = 4, p.threads = 2;
    d.vocabulary = Vocabulary::train(images, p);

    // A 300-frame loop drive; frames after its last revisit are not rendered.
    o.route = synth::RouteKind::loop, o.frames = 300, o.seed = 6, o.min_speed = 8;
    const synth::SynthScene scene(o);
    d.camera = scene.rig().camera;
    d.poses = scene.kitti_poses();
    d.truth = find_loop_pairs(d.poses);
    if (!d.truth.empty()) d.poses.resize(d.truth.back().j + 1);
    for (size_t f = 0; f < d.poses.size(); ++f) {
      scene.render(f, 2, bgr, &depth, 2);
      d.features.push_back(orb.extract(bgr));
      d.depth.emplace_back();
      for (const cv::KeyPoint& kp : d.features.back().keypoints)
        d.depth.back().push_back(depth.at<float>(cvRound(kp.pt.y), cvRound(kp.pt.x)));
    }
    return d;
  }();
  return s;
}

std::vector<Loop> detect(const SynthLoops& d, bool with_depth) {
  LoopDetectorConfig config;
  config.restart_after_loop = false;  // every consistent query checked: recall over revisit frames
  LoopDetector detector(d.vocabulary, config, d.camera);
  std::vector<Loop> loops;
  for (size_t f = 0; f < d.features.size(); ++f) {
    const FrameDecision r =
        detector.process(static_cast<int>(f), 0.1 * f, d.features[f], with_depth ? d.depth[f] : std::vector<float>());
    if (r.loop) loops.push_back(*r.loop);
  }
  return loops;
}

double rotation_error_deg(const SynthLoops& d, const Loop& l) {
  const Pose T_gt = d.poses[l.earlier].inverse() * d.poses[l.later];
  return so3::angle(T_gt.linear().transpose() * l.T_earlier_later.linear()) * 180 / M_PI;
}

TEST(LoopDetector, FindsMostSyntheticRevisitsWithoutFalseLoops) {
  const SynthLoops& d = synth_loops();
  ASSERT_GT(d.truth.size(), 100u)
      << "the synthetic loop drive (seed 6) no longer revisits its start: pick another seed";
  const std::vector<Loop> loops = detect(d, false);
  const LoopScores s = evaluate_loops(loops, d.poses, d.truth, {});
  // A false loop is a different place: a loop must join cameras on the same street in the same direction
  // (within 15 m and 45 deg; nb_synth's ground-truth pairs use 3 m and 30 deg, a subset), with an estimated
  // relative rotation that agrees with the ground truth.
  LoopCriteria same_place = LoopCriteria::same_place();
  same_place.max_distance = 15;
  for (const Loop& l : loops) {
    EXPECT_EQ(classify_loop(d.poses, static_cast<size_t>(l.earlier), static_cast<size_t>(l.later), same_place),
              LoopKind::same_direction)
        << "false loop " << l.earlier << " " << l.later;
    EXPECT_LT(rotation_error_deg(d, l), 5.0) << "loop " << l.earlier << " " << l.later;
    EXPECT_GE(l.later - l.earlier, LoopDetectorConfig().exclude_recent_frames);
    EXPECT_GE(l.inliers, LoopDetectorConfig().geometry.min_inliers);
    EXPECT_FALSE(l.metric);
  }
  EXPECT_GE(s.recall(), 0.7) << s.revisits_found << " of " << s.revisits << " revisit frames found";
}

TEST(LoopDetector, PnpWithDepthRecoversTheRelativePose) {
  const SynthLoops& d = synth_loops();
  const std::vector<Loop> loops = detect(d, true);
  ASSERT_GT(loops.size(), 20u);
  std::vector<double> t_err, r_err;
  for (const Loop& l : loops) {
    EXPECT_TRUE(l.metric);
    const Pose T_gt = d.poses[l.earlier].inverse() * d.poses[l.later];
    t_err.push_back((T_gt.translation() - l.T_earlier_later.translation()).norm());
    r_err.push_back(rotation_error_deg(d, l));
  }
  std::sort(t_err.begin(), t_err.end());
  std::sort(r_err.begin(), r_err.end());
  EXPECT_LT(t_err[t_err.size() / 2], 0.2) << "median translation error (m)";
  EXPECT_LT(r_err[r_err.size() / 2], 1.0) << "median rotation error (deg)";
  EXPECT_LT(t_err[t_err.size() * 9 / 10], 1.0) << "90th percentile translation error (m)";
}

// A place descriptor that knows the answer: closeness to anchor cameras along the route (position and
// heading), so that this test checks the learned detector's own stages (nearest neighbours, islands, temporal
// consistency, brute-force matching and PnP on the rendered images), not a net.
std::vector<float> oracle_descriptor(const std::vector<Pose>& poses, size_t frame) {
  std::vector<float> v;
  const Pose& T = poses[frame];
  for (size_t a = 0; a < poses.size(); a += 5) {
    const double dist2 = (T.translation() - poses[a].translation()).squaredNorm();
    const double heading = std::max(0.0, T.linear().col(2).dot(poses[a].linear().col(2)));
    v.push_back(static_cast<float>(std::exp(-dist2 / (2 * 4.0 * 4.0)) * heading * heading + 1e-3));
  }
  return v;
}

TEST(LoopDetector, LearnedModeFindsTheRevisitsOfAnOracleDescriptorAndChecksThemOnTheImages) {
  const SynthLoops& d = synth_loops();
  LoopDetectorConfig config;
  config.restart_after_loop = false;
  const int dim = static_cast<int>(oracle_descriptor(d.poses, 0).size());
  LoopDetector detector(dim, config, d.camera);
  EXPECT_TRUE(detector.learned());
  EXPECT_THROW(detector.process(0, 0, d.features[0], d.depth[0]), nb::Error) << "a learned detector needs descriptors";
  std::vector<Loop> loops;
  for (size_t f = 0; f < d.features.size(); ++f) {
    const FrameDecision r =
        detector.process(static_cast<int>(f), 0.1 * f, d.features[f], d.depth[f], oracle_descriptor(d.poses, f));
    if (r.loop) loops.push_back(*r.loop);
  }
  const LoopScores s = evaluate_loops(loops, d.poses, d.truth, {});
  EXPECT_EQ(s.false_positives, 0);
  EXPECT_GE(s.recall(), 0.7) << s.revisits_found << " of " << s.revisits << " revisit frames found";
  for (const Loop& l : loops) {
    EXPECT_TRUE(l.metric);
    EXPECT_LT(rotation_error_deg(d, l), 2.0) << "loop " << l.earlier << " " << l.later;
  }
  // The bag-of-words detector refuses a descriptor: one source per detector.
  LoopDetector bow(d.vocabulary, config, d.camera);
  EXPECT_THROW(bow.process(0, 0, d.features[0], {}, oracle_descriptor(d.poses, 0)), nb::Error);
}

// One query of a revisit that looks elsewhere (its descriptor mixed with a far-away frame's, which then makes
// the best island): with prefer_agreeing_island the run goes on through it and the next frames are accepted;
// with DBoW2's rule (the best island) the run starts over and the next min_consecutive frames are not.
TEST(LoopDetector, AQueryThatLooksElsewhereBreaksTheRunOnlyWithoutPreferringTheAgreeingIsland) {
  const SynthLoops& d = synth_loops();
  std::vector<int> revisits;
  for (const LoopPair& p : d.truth)
    if (revisits.empty() || revisits.back() != static_cast<int>(p.j)) revisits.push_back(static_cast<int>(p.j));
  ASSERT_GT(revisits.size(), 40u);
  const int odd = revisits[20];
  const auto accepted_after = [&](bool prefer) {
    LoopDetectorConfig config;
    config.restart_after_loop = false;
    config.min_similarity = -1;  // every neighbour a candidate: both islands exist at the odd query
    config.prefer_agreeing_island = prefer;
    LoopDetector detector(static_cast<int>(oracle_descriptor(d.poses, 0).size()), config, d.camera);
    std::vector<int> accepted;
    for (size_t f = 0; f < d.features.size(); ++f) {
      std::vector<float> v = oracle_descriptor(d.poses, f);
      if (static_cast<int>(f) == odd) {
        const std::vector<float> far = oracle_descriptor(d.poses, 100);
        for (size_t k = 0; k < v.size(); ++k) v[k] = 0.3f * v[k] + far[k];
      }
      const FrameDecision r = detector.process(static_cast<int>(f), 0.1 * f, d.features[f], d.depth[f], v);
      if (r.loop && r.loop->later > odd && r.loop->later <= odd + 6) accepted.push_back(r.loop->later);
    }
    return accepted.size();
  };
  EXPECT_GE(accepted_after(true), 5u);
  EXPECT_EQ(accepted_after(false), 0u);
}

#endif

}  // namespace
}  // namespace nb::place
