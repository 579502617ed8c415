// A global place descriptor from the depth net's encoder (learned place recognition): the last two stages in
// vertical strips, each strip GeM-pooled and unit length, all together at unit length (left kept from right).
#pragma once
#include <torch/types.h>

#include <vector>

namespace nb {

constexpr double kPlaceGemPower = 3.0;  // GeM's p: between average (1) and max pooling (infinity)
constexpr int kPlaceRegions = 4;  // vertical strips per stage (1, 2, 4 measured: docs/results/place_recognition.md)

// features: the encoder's maps (DepthNet::encode) -> [B, 4 (C3 + C4)] with unit rows (3072 for ResNet-18/34),
// strip by strip. Strip k of a W-column map spans columns floor(k W / 4) to ceil((k + 1) W / 4) (adaptive
// pooling's bounds, so every width gives 4 strips; they overlap by a column where 4 does not divide W).
torch::Tensor place_descriptor(const std::vector<torch::Tensor>& features);

}  // namespace nb
