// The loop detector's exclusion window (frames and seconds) and temporal consistency on a stream that shows
// the same image every frame, so that every old enough frame is a candidate.
#include <gtest/gtest.h>

#include <random>

#include "backend/place_recognition/loop_detector.h"

namespace nb::place {
namespace {

struct SameImageStream {
  Vocabulary vocabulary;
  OrbFeatures features;
  SameImageStream() {
    std::mt19937_64 rng(8);
    std::vector<std::vector<Descriptor>> images(10);
    for (auto& im : images)
      for (int f = 0; f < 100; ++f) {
        Descriptor d;
        for (auto& b : d.bits) b = rng();
        im.push_back(d);
      }
    VocabularyParams p;
    p.k = 8, p.L = 3;
    vocabulary = Vocabulary::train(images, p);
    features.descriptors = images[0];
    features.keypoints.resize(features.descriptors.size());
  }
};

PinholeCamera camera() {
  PinholeCamera c;
  c.fx = c.fy = 200, c.cx = 100, c.cy = 50, c.width = 200, c.height = 100;
  return c;
}

TEST(LoopWindow, CandidatesRespectTheFrameWindowAndNeedConsecutiveAgreement) {
  const SameImageStream s;
  LoopDetectorConfig cfg;
  cfg.geometric_check = false;
  cfg.exclude_recent_frames = 20;
  cfg.min_consecutive = 6;
  LoopDetector detector(s.vocabulary, cfg, camera());
  int first_candidate = -1, first_loop = -1;
  std::vector<int> loops;
  for (int f = 0; f < 40; ++f) {
    const FrameDecision d = detector.process(f, 0.1 * f, s.features);
    if (d.candidate >= 0) {
      EXPECT_LE(d.candidate, f - cfg.exclude_recent_frames);
      if (first_candidate < 0) first_candidate = f;
    }
    if (d.loop) loops.push_back(f);
    if (d.loop && first_loop < 0) {
      first_loop = f;
      EXPECT_EQ(d.loop->later, f);
      EXPECT_LE(d.loop->earlier, f - cfg.exclude_recent_frames);
      EXPECT_NEAR(d.loop->score, 1.0, 1e-9);  // the same image: normalised score 1
    }
  }
  EXPECT_EQ(first_candidate, cfg.exclude_recent_frames);  // frame 0 becomes eligible at frame 20
  // The candidate must be preceded by 6 agreeing queries: the 7th is checked (the paper's rule).
  EXPECT_EQ(first_loop, cfg.exclude_recent_frames + cfg.min_consecutive);
  // After an accepted loop the count starts over: one loop per min_consecutive + 1 frames of a revisit.
  ASSERT_GE(loops.size(), 2u);
  for (size_t k = 1; k < loops.size(); ++k) EXPECT_EQ(loops[k] - loops[k - 1], cfg.min_consecutive + 1);
  // Without the restart, every query after the first loop closes one.
  cfg.restart_after_loop = false;
  LoopDetector every(s.vocabulary, cfg, camera());
  int accepted = 0;
  for (int f = 0; f < 40; ++f) accepted += every.process(f, 0.1 * f, s.features).loop.has_value();
  EXPECT_EQ(accepted, 40 - first_loop);
}

TEST(LoopWindow, SecondsWindowAppliesToo) {
  const SameImageStream s;
  LoopDetectorConfig cfg;
  cfg.geometric_check = false;
  cfg.exclude_recent_frames = 1;
  cfg.exclude_recent_seconds = 10.5;
  cfg.min_consecutive = 0;  // no temporal check: the first candidate is verified
  LoopDetector detector(s.vocabulary, cfg, camera());
  int first_loop = -1;
  for (int f = 0; f < 20 && first_loop < 0; ++f)
    if (detector.process(f, 1.0 * f, s.features).loop) first_loop = f;
  EXPECT_EQ(first_loop, 11);                                   // frame 0 is 11 s old at frame 11
  EXPECT_THROW(detector.process(5, 99.0, s.features), Error);  // frames must increase
}

}  // namespace
}  // namespace nb::place
