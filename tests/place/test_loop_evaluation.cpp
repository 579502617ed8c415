// The definition of a true loop (nb/eval/loop_truth.h) on hand-placed cameras, the pair-file reader's
// errors, and precision / recall of detections counted by hand.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "backend/place_recognition/loop_evaluation.h"
#include "nb/eval/loop_truth.h"
#include "support/error_message.h"
#include "support/test_data.h"

namespace nb::place {
namespace {

// A camera `distance` m to the side (x) of the origin camera, its optical axis turned `yaw_deg` about y.
Pose camera_at(double distance, double yaw_deg) {
  Pose T = Pose::Identity();
  T.linear() = Eigen::AngleAxisd(yaw_deg * M_PI / 180, Eigen::Vector3d::UnitY()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(distance, 0, 0);
  return T;
}

// Frame 0 at the origin looking along z, frame 60 the candidate revisit, the other frames of 0..100 far
// from both and from each other.
std::vector<Pose> trajectory_with(const Pose& revisit) {
  std::vector<Pose> T;
  for (int f = 0; f <= 100; ++f) T.push_back(camera_at(100 + 20 * f, 0));
  T[0] = Pose::Identity();
  T[60] = revisit;
  return T;
}

TEST(LoopTruth, GroundTruthIsStricterThanSamePlace) {
  const LoopCriteria truth = LoopCriteria::ground_truth(), place = LoopCriteria::same_place();
  struct Case {
    double distance, yaw_deg;
    LoopKind ground_truth, same_place;
  };
  // Thresholds: ground truth 3 m / 30 deg, opposite 5 m / >= 150 deg; same place 10 m / 45 deg, 8 m / 135 deg.
  const Case cases[] = {
      {2.0, 20, LoopKind::same_direction, LoopKind::same_direction},
      {2.0, -29, LoopKind::same_direction, LoopKind::same_direction},
      {3.5, 0, LoopKind::none, LoopKind::same_direction},
      {2.0, 40, LoopKind::none, LoopKind::same_direction},
      {9.9, 44, LoopKind::none, LoopKind::same_direction},
      {10.5, 0, LoopKind::none, LoopKind::none},
      {2.0, 60, LoopKind::none, LoopKind::none},
      {2.0, 90, LoopKind::none, LoopKind::none},
      {4.0, 160, LoopKind::opposite_direction, LoopKind::opposite_direction},
      {4.0, -151, LoopKind::opposite_direction, LoopKind::opposite_direction},
      {6.0, 180, LoopKind::none, LoopKind::opposite_direction},
      {4.0, 140, LoopKind::none, LoopKind::opposite_direction},
      {8.5, 180, LoopKind::none, LoopKind::none},
      {4.0, 130, LoopKind::none, LoopKind::none},
  };
  for (const Case& c : cases) {
    const std::vector<Pose> T = trajectory_with(camera_at(c.distance, c.yaw_deg));
    EXPECT_EQ(classify_loop(T, 0, 60, truth), c.ground_truth) << c.distance << " m, " << c.yaw_deg << " deg";
    EXPECT_EQ(classify_loop(T, 60, 0, truth), c.ground_truth) << "symmetric";
    EXPECT_EQ(classify_loop(T, 0, 60, place), c.same_place) << c.distance << " m, " << c.yaw_deg << " deg";
    // find_loop_pairs lists exactly the pair classify_loop finds.
    const std::vector<LoopPair> same = find_loop_pairs(T, truth), opposite = find_loop_pairs(T, truth, true);
    EXPECT_EQ(same.size(), c.ground_truth == LoopKind::same_direction ? 1u : 0u);
    EXPECT_EQ(opposite.size(), c.ground_truth == LoopKind::opposite_direction ? 1u : 0u);
    for (const LoopPair& p : same) EXPECT_EQ(p, (LoopPair{0, 60}));
  }
  // The gap: ground truth needs 50 frames between the two, same place none; frames outside are no loop.
  std::vector<Pose> T = trajectory_with(Pose::Identity());
  T[49] = Pose::Identity();
  EXPECT_EQ(classify_loop(T, 0, 49, truth), LoopKind::none);
  EXPECT_EQ(classify_loop(T, 0, 50, truth), LoopKind::none);  // frame 50 is 100 m away
  EXPECT_EQ(classify_loop(T, 0, 60, truth), LoopKind::same_direction);
  EXPECT_EQ(classify_loop(T, 0, 49, place), LoopKind::same_direction);
  EXPECT_EQ(classify_loop(T, 0, 101, place), LoopKind::none);
  EXPECT_EQ(find_loop_pairs(T, truth), (std::vector<LoopPair>{{0, 60}}));
  // No gap: every pair at one place, but no frame with itself.
  EXPECT_EQ(find_loop_pairs(T, place), (std::vector<LoopPair>{{0, 49}, {0, 60}, {49, 60}}));
  EXPECT_EQ(classify_loop(T, 60, 60, place), LoopKind::none);
}

TEST(LoopTruth, PairFilesRoundTripAndBadLinesNameFileAndLine) {
  const std::string dir = test::temp_dir("loop_truth");
  const std::vector<LoopPair> pairs = {{0, 60}, {3, 70}, {1, 71}};
  write_loop_pairs(dir + "/ok.txt", pairs);
  EXPECT_EQ(read_loop_pairs(dir + "/ok.txt"), pairs);
  const auto error_of = [&](const std::string& text) {
    std::ofstream(dir + "/bad.txt") << text;
    return test::error_message([&] { read_loop_pairs(dir + "/bad.txt"); });
  };
  EXPECT_NE(error_of("0 60\n1 2 3\n").find("bad.txt:2: expected 'i j', got 3 numbers"), std::string::npos);
  EXPECT_NE(error_of("5\n").find("bad.txt:1: expected 'i j', got 1 numbers"), std::string::npos);
  EXPECT_NE(error_of("60 0\n").find("bad.txt:1: expected frame indices 0 <= i < j"), std::string::npos);
  EXPECT_NE(error_of("-1 5\n").find("0 <= i < j"), std::string::npos);
  EXPECT_NE(error_of("1.5 5\n").find("0 <= i < j"), std::string::npos);
  EXPECT_NE(error_of("1 x\n").find("bad.txt:1"), std::string::npos);
  EXPECT_TRUE(read_loop_pairs(dir + "/missing.txt", true).empty());
  EXPECT_NE(test::error_message([&] { read_loop_pairs(dir + "/missing.txt"); }).find("missing.txt"), std::string::npos);
}

TEST(LoopEvaluation, PrecisionAndRecallCountedByHand) {
  // Frames 0..99 along z, 1 m apart; 100..199 drive the same street again, 200..249 back the other way
  // from z = 49 to 0.
  std::vector<Pose> T;
  for (int f = 0; f < 250; ++f) {
    Pose p = f < 200 ? Pose::Identity() : camera_at(0, 180);
    const int s = f < 100 ? f : f < 200 ? f - 100 : 249 - f;
    p.translation() = Eigen::Vector3d(0, 0, s);
    T.push_back(p);
  }
  const std::vector<LoopPair> same = {{10, 110}, {20, 120}, {30, 130}}, opposite = {{40, 209}};
  const auto loop = [](int earlier, int later) {
    Loop l;
    l.earlier = earlier, l.later = later;
    return l;
  };
  // True: 110 (exact), 122 (2 m off: true by same_place though not a ground-truth pair), 209 (opposite).
  // False: 150 joined with 10 (40 m apart).
  const std::vector<Loop> loops = {loop(10, 110), loop(20, 122), loop(40, 209), loop(10, 150)};
  const LoopScores s = evaluate_loops(loops, T, same, opposite);
  EXPECT_EQ(s.accepted, 4);
  EXPECT_EQ(s.true_positives, 3);
  EXPECT_EQ(s.false_positives, 1);
  EXPECT_DOUBLE_EQ(s.precision(), 0.75);
  EXPECT_EQ(s.revisits, 3);
  EXPECT_EQ(s.revisits_found, 1);  // 110 only: 122 is not a ground-truth revisit frame
  EXPECT_EQ(s.opposite_revisits, 1);
  EXPECT_EQ(s.opposite_revisits_found, 1);
}

}  // namespace
}  // namespace nb::place
