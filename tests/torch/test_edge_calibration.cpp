// Edge calibration (train/edge_calibration.h): training sequences without any ground-truth revisit give no
// loop sigmas, and are refused at the export naming the cause rather than written as zeros.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include "nb/data/kitti_sequence.h"
#include "support/error_message.h"
#include "support/test_data.h"
#include "support/tiny_world.h"
#include "train/edge_calibration.h"

TEST(EdgeCalibration, TrainingSequencesWithoutRevisitsAreRefused) {
  const std::string root = nb::test::temp_dir("edge_calibration_data");
  nb::test::write_tiny_sequence(root);  // 40 frames of one street: no revisit
  const nb::KittiSequence seq(root, "00");
  nb::CalibrationInput in;
  in.width = 128;
  in.height = 64;
  int asked = 0;
  const nb::SequencePoseFunction at_rest = [&](const nb::KittiSequence&) {
    ++asked;
    return nb::PoseFunction([](const torch::Tensor& x) { return torch::zeros({x.size(0), 6, 6}); });
  };
  const std::string error = nb::test::error_message([&] { nb::calibrate_edge_sigmas(at_rest, {&seq}, in); });
  EXPECT_NE(error.find("calibration: the training sequences have no ground-truth revisits"), std::string::npos)
      << error;
  EXPECT_EQ(asked, 1);  // one pose function per sequence
}
