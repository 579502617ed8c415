// The place descriptor against its definition computed element by element (strips at widths 4 divides and
// does not, as KITTI's 416 px gives at 1/32), and its invariance to a uniform scale of the features.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <algorithm>
#include <cmath>

#include "nb/models/place_descriptor.h"

namespace {

// Per stage and strip k of 4 (columns floor(k W / 4) to ceil((k + 1) W / 4)), per channel (mean of x^3)^(1/3),
// the strip's vector at unit length; everything together at unit length. Doubles, loops.
std::vector<double> reference_descriptor(const std::vector<torch::Tensor>& features, int64_t b) {
  std::vector<double> out;
  for (size_t stage = features.size() - 2; stage < features.size(); ++stage) {
    const auto f = features[stage][b].to(torch::kFloat64).contiguous();
    const auto a = f.accessor<double, 3>();
    const int64_t C = f.size(0), H = f.size(1), W = f.size(2);
    for (int64_t k = 0; k < 4; ++k) {
      const int64_t x0 = k * W / 4, x1 = ((k + 1) * W + 3) / 4;
      std::vector<double> gem;
      double norm = 0;
      for (int64_t c = 0; c < C; ++c) {
        double sum = 0;
        for (int64_t y = 0; y < H; ++y)
          for (int64_t x = x0; x < x1; ++x) sum += std::pow(std::max(a[c][y][x], 1e-6), 3.0);
        gem.push_back(std::cbrt(sum / double(H * (x1 - x0))));
        norm += gem.back() * gem.back();
      }
      for (double g : gem) out.push_back(g / std::sqrt(norm));
    }
  }
  double norm = 0;
  for (double v : out) norm += v * v;
  for (double& v : out) v /= std::sqrt(norm);
  return out;
}

TEST(PlaceDescriptor, IsTheUnitGemOfFourStripsOfTheLastTwoStagesAtAnyWidth) {
  torch::manual_seed(5);
  for (const int64_t W : {8, 13, 3}) {
    // The encoder's five maps; only the last two count. ReLU-like: non-negative, some exact zeros.
    std::vector<torch::Tensor> features;
    for (int64_t s = 0; s < 3; ++s) features.push_back(torch::rand({2, 4, 8, 8}));
    features.push_back(torch::relu(torch::randn({2, 6, 4, 2 * W})));
    features.push_back(torch::relu(torch::randn({2, 10, 2, W})));
    const torch::Tensor d = nb::place_descriptor(features);
    ASSERT_EQ(d.sizes(), (std::vector<int64_t>{2, 4 * (6 + 10)})) << "width " << W;
    for (int64_t b = 0; b < 2; ++b) {
      const std::vector<double> ref = reference_descriptor(features, b);
      for (size_t k = 0; k < ref.size(); ++k)
        EXPECT_NEAR(d[b][static_cast<int64_t>(k)].item<double>(), ref[k], 1e-5) << "width " << W << ", value " << k;
    }
    // GeM and the normalisations make it blind to a uniform gain of the activations.
    std::vector<torch::Tensor> scaled;
    for (const auto& f : features) scaled.push_back(f * 3.5);
    EXPECT_LT((nb::place_descriptor(scaled) - d).abs().max().item<double>(), 1e-5);
  }
}

}  // namespace
