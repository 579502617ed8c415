// The nb_train loop: data, nets, Adam with the step schedule, losses, logging (progress bar + JSONL),
// atomic checkpoints, resume, Ctrl-C, NaN/Inf guard, wall-clock budget and per-epoch validation.
#pragma once
#include <string>

#include "train/train_config.h"

namespace nb {

struct TrainResult {
  long long steps = 0;       // steps done when the run ended
  bool interrupted = false;  // Ctrl-C
  double final_loss = 0;     // mean total loss over the last log interval
};

// Runs training as configured. resume: continue from <out_dir>/checkpoint.pt (must exist).
// Throws nb::Error on bad data, a missing checkpoint or a non-finite loss (the last checkpoint stays).
TrainResult train(const TrainConfig& config, bool resume);

// Learning rate at `step` of `total`: lr halved after every lr_halve_every * total steps.
double scheduled_lr(const TrainConfig& config, long long step, long long total);

}  // namespace nb
