// Edge information calibrated on training sequences with ground truth: the pose net's residuals over the
// window edges of consecutive windows (kind local) and over the crossed windows of true revisits (kind
// loop), so that nb_infer's chi-square loop rejection means what it says.
#pragma once
#include <c10/core/Device.h>

#include <functional>
#include <vector>

#include "nb/data/kitti_sequence.h"
#include "nb/eval/edge_sigmas.h"
#include "nb/models/pose_windows.h"

namespace nb {

struct CalibrationInput {
  int width = 416, height = 128, window = 3, camera = 2;
  size_t max_frames = 1000;  // frames per sequence whose window edges are scored (the first ones)
  size_t max_loops = 200;    // ground-truth revisit pairs per sequence, spread over the whole sequence
  c10::Device device = c10::Device(c10::kCPU);
};

// The pose function nb_infer will run on a sequence (the net, refined with that sequence's intrinsics or not).
using SequencePoseFunction = std::function<PoseFunction(const KittiSequence&)>;

// Sequences without poses are an error; sequences without revisits add only local residuals (none with
// one at all: an error, as there would be no loop sigmas).
EdgeSigmas calibrate_edge_sigmas(const SequencePoseFunction& net_for,
                                 const std::vector<const KittiSequence*>& sequences, const CalibrationInput& in);

}  // namespace nb
