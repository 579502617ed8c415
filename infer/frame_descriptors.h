// Global place descriptors of a sequence's frames for learned loop detection: the exported depth net's
// describe method (nb/models/place_descriptor.h) on the frames at the net's size, a batch at a time.
#pragma once
#include <c10/core/Device.h>
#include <torch/types.h>

#include <vector>

#include "infer/exported_models.h"

namespace nb {

// frames[t]: [3, H, W] in [0, 1] (nb::sequence_tensors) -> one unit descriptor per frame, in order.
std::vector<std::vector<float>> describe_frames(const DescriptorFunction& describe,
                                                const std::vector<torch::Tensor>& frames, const c10::Device& device);

}  // namespace nb
