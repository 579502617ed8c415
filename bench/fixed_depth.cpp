// The fixed depth of every frame of a sequence that the pose-side benches score against.
#include "bench/fixed_depth.h"

#include <torch/torch.h>

#include "nb/base/error.h"
#include "nb/config/config_reader.h"
#include "nb/models/depth_net.h"
#include "nb/models/pose_net.h"
#include "nb/torch/window_dataset.h"
#include "train/checkpoint.h"
#include "train/train_config.h"

namespace nb {

std::vector<torch::Tensor> fixed_depth(const KittiSequence& sequence, const std::string& source, int width, int height,
                                       double min_depth, double max_depth) {
  std::vector<torch::Tensor> depth;
  if (source == "gt" || source == "gt-sky-far") {
    const double no_depth = source == "gt" ? min_depth : max_depth;
    for (size_t f = 0; f < sequence.size(); ++f) {
      if (!sequence.has_depth(2, f)) fail(sequence.depth_path(2, f), ": missing (--depth gt needs depth_2/)");
      const cv::Mat d = sequence.depth(2, f, width, height);
      const auto t = torch::from_blob(const_cast<float*>(d.ptr<float>()), {1, height, width}, torch::kFloat32).clone();
      depth.push_back(t.masked_fill(t <= 0, no_depth).clamp(min_depth, max_depth));
    }
    return depth;
  }
  const TrainConfig c = read_train_config(load_yaml_file(source + "/config.yaml"), source + "/config.yaml");
  DepthNet depth_net(c.depth);
  PoseNet unused(c.pose);
  load_checkpoint_nets(source, depth_net, unused);
  depth_net->eval();
  torch::NoGradGuard no_grad;
  for (size_t f = 0; f < sequence.size(); ++f) {
    const auto image = image_to_tensor(sequence.image(2, f, true, width, height)).unsqueeze(0);
    depth.push_back(
        disp_to_depth(depth_net->forward(image)[0], c.loss.min_depth, c.loss.max_depth).view({1, height, width}));
  }
  return depth;
}

}  // namespace nb
