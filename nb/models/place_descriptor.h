// A global place descriptor from the depth net's encoder (learned place recognition): the last two stages each
// cut into vertical strips, each strip generalised-mean pooled (GeM, p = 3) and L2-normalised, all concatenated
// and normalised again. The strips keep what is left from what is right (the two sides of a street).
#pragma once
#include <torch/types.h>

#include <vector>

namespace nb {

constexpr double kPlaceGemPower = 3.0;  // GeM's p: between average (1) and max pooling (infinity)
constexpr int kPlaceRegions = 4;  // vertical strips per stage (1, 2, 4 measured: docs/results/place_recognition.md)

// features: the encoder's maps (DepthNet::encode) -> [B, 4 (C3 + C4)] with unit rows (3072 for ResNet-18/34).
torch::Tensor place_descriptor(const std::vector<torch::Tensor>& features);

}  // namespace nb
