// EvalMode: a module in eval mode (batch-norm running statistics) for a scope, its previous mode restored
// on every exit path.
#pragma once
#include <torch/nn/module.h>

namespace nb {

class EvalMode {
 public:
  explicit EvalMode(torch::nn::Module& module) : module_(module), was_training_(module.is_training()) {
    module_.eval();
  }
  ~EvalMode() { module_.train(was_training_); }
  EvalMode(const EvalMode&) = delete;
  EvalMode& operator=(const EvalMode&) = delete;

 private:
  torch::nn::Module& module_;
  bool was_training_;
};

}  // namespace nb
