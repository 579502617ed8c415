// The fixed depth of every frame of a sequence that the pose-side benches score against: the renderer's
// depth_2/ or a checkpoint's depth net, frozen.
#pragma once

#include <torch/types.h>

#include <string>
#include <vector>

#include "nb/data/kitti_sequence.h"

namespace nb {

// source: "gt" (depth_2/; pixels without depth, the sky, at min_depth: they leave the loss), "gt-sky-far"
// (the sky at max_depth) or a checkpoint folder (its depth net). Each tensor is [1, height, width], metres.
std::vector<torch::Tensor> fixed_depth(const KittiSequence& sequence, const std::string& source, int width, int height,
                                       double min_depth, double max_depth);

}  // namespace nb
