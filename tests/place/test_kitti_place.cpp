// Real KITTI frames (shared data): consecutive frames of one place score far above frames of the other
// sequence, and the geometric check recovers the ground-truth relative motion between two frames.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "backend/place_recognition/geometric_check.h"
#include "backend/place_recognition/orb_extractor.h"
#include "backend/place_recognition/vocabulary.h"
#include "nb/data/kitti_sequence.h"
#include "nb/geometry/so3.h"
#include "support/test_data.h"

namespace nb::place {
namespace {

cv::Mat grey(const std::string& relative) {
  const std::string path = test::shared_data("kitti/sequences/" + relative);
  const cv::Mat im = cv::imread(path, cv::IMREAD_GRAYSCALE);
  if (im.empty()) ADD_FAILURE() << "cannot read " << path;
  return im;
}

struct KittiPlaceData {
  OrbExtractor orb{OrbConfig{}};
  Vocabulary vocabulary;
  std::map<std::string, OrbFeatures> features;
  BowVector bow(const std::string& name) const { return vocabulary.transform(features.at(name).descriptors); }
};

// Vocabulary from held-out frames (00: 0, 5; 06: 12, 17), with many features each so that it has enough
// words (~30k) for unrelated images to share few; features of the test frames.
const KittiPlaceData& data() {
  static const KittiPlaceData d = [] {
    KittiPlaceData k;
    OrbConfig dense;
    dense.features = 8000, dense.min_fast_threshold = 5;
    const OrbExtractor training_orb(dense);
    std::vector<std::vector<Descriptor>> training;
    for (const char* f :
         {"00/image_0/000000.png", "00/image_0/000005.png", "06/image_0/000012.png", "06/image_2/000017.png"})
      training.push_back(training_orb.extract(grey(f)).descriptors);
    VocabularyParams p;
    p.k = 10, p.L = 5;
    k.vocabulary = Vocabulary::train(training, p);
    for (const char* f :
         {"00/image_0/000001.png", "00/image_0/000002.png", "00/image_0/000003.png", "00/image_0/000004.png",
          "06/image_2/000013.png", "06/image_2/000014.png", "06/image_0/000435.png", "06/image_0/000436.png"})
      k.features[f] = k.orb.extract(grey(f));
    return k;
  }();
  return d;
}

TEST(KittiPlace, ConsecutiveFramesScoreFarAboveTheOtherSequence) {
  NB_REQUIRE_SHARED_DATA();
  const KittiPlaceData& d = data();
  for (const auto& [name, f] : d.features)
    EXPECT_EQ(static_cast<int>(f.descriptors.size()), OrbConfig().features) << name;
  const std::vector<std::pair<std::string, std::string>> same = {{"00/image_0/000001.png", "00/image_0/000002.png"},
                                                                 {"00/image_0/000002.png", "00/image_0/000003.png"},
                                                                 {"00/image_0/000003.png", "00/image_0/000004.png"},
                                                                 {"06/image_2/000013.png", "06/image_2/000014.png"},
                                                                 {"06/image_0/000435.png", "06/image_0/000436.png"}};
  double min_same = 1, max_cross = 0, mean_same = 0, mean_cross = 0;
  int n_cross = 0;
  for (const auto& [a, b] : same) {
    const double s = d.vocabulary.score(d.bow(a), d.bow(b));
    min_same = std::min(min_same, s);
    mean_same += s / same.size();
  }
  for (const auto& [a, fa] : d.features)
    for (const auto& [b, fb] : d.features)
      if (a.substr(0, 2) == "00" && b.substr(0, 2) == "06") {
        const double s = d.vocabulary.score(d.bow(a), d.bow(b));
        max_cross = std::max(max_cross, s);
        mean_cross += s, ++n_cross;
      }
  mean_cross /= n_cross;
  // Every same-place pair beats every cross-sequence pair by a factor 2, and on average by a factor 3.
  EXPECT_GT(min_same, 2 * max_cross) << "lowest same-place score " << min_same << ", highest cross score " << max_cross;
  EXPECT_GT(mean_same, 3 * mean_cross) << "mean same-place score " << mean_same << ", mean cross " << mean_cross;
}

TEST(KittiPlace, EssentialMatrixRecoversGroundTruthMotion) {
  NB_REQUIRE_SHARED_DATA();
  const KittiPlaceData& d = data();
  const KittiSequence seq(test::shared_data("kitti"), "00", false);
  const OrbFeatures& a = d.features.at("00/image_0/000001.png");
  const OrbFeatures& b = d.features.at("00/image_0/000004.png");
  BowVector bow_a, bow_b;
  FeatureVector fa, fb;
  d.vocabulary.transform(a.descriptors, bow_a, fa, 2);
  d.vocabulary.transform(b.descriptors, bow_b, fb, 2);
  const GeometricCheckConfig cfg;
  const std::vector<Match> matches = match_guided(fa, a.descriptors, fb, b.descriptors, cfg.max_hamming, cfg.ratio);
  std::vector<cv::Point2f> pa, pb;
  for (const auto& kp : a.keypoints) pa.push_back(kp.pt);
  for (const auto& kp : b.keypoints) pb.push_back(kp.pt);
  const GeometricResult r = verify_essential(pa, pb, matches, seq.camera(0), cfg);
  ASSERT_TRUE(r.accepted) << r.inliers << " inliers of " << r.matches;
  const Pose T_1_4 = seq.poses()[1].inverse() * seq.poses()[4];
  const double rot_err = so3::angle(T_1_4.linear().transpose() * r.T_a_b.linear()) * 180 / M_PI;
  const double dir_err =
      std::acos(std::clamp(T_1_4.translation().normalized().dot(r.T_a_b.translation()), -1.0, 1.0)) * 180 / M_PI;
  EXPECT_LT(rot_err, 0.5);
  EXPECT_LT(dir_err, 5.0);
  EXPECT_GT(r.inliers, r.matches / 3);
  EXPECT_FALSE(r.metric);
}

}  // namespace
}  // namespace nb::place
