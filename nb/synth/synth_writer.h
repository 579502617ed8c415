// Writes a synthetic sequence in KITTI odometry layout under `root`:
//   sequences/XX/{image_2,image_3}/NNNNNN.png, sequences/XX/depth_2/NNNNNN.png (uint16, depth x 256,
//   0 = no depth), sequences/XX/calib.txt, sequences/XX/times.txt, poses/XX.txt (camera 0 = left),
//   loops/XX.txt (same-direction revisits, "i j" a line) and loops/XX_opposite.txt; with write_grey also
//   image_0, image_1 (grey copies: cameras 0 and 1 coincide with 2 and 3, see stereo_rig.h).
#pragma once
#include <string>

#include "nb/eval/loop_truth.h"
#include "nb/synth/synth_options.h"

namespace nb::synth {

struct SequenceInfo {
  size_t frames = 0;
  double length_m = 0;  // driven distance
  size_t loop_pairs = 0, opposite_pairs = 0;
  double seconds = 0;  // wall time to render and write
};

SequenceInfo generate_sequence(const SynthOptions& options, const std::string& root, const std::string& seq,
                               const LoopCriteria& loops = {});

}  // namespace nb::synth
