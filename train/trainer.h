// The nb_train loop: data, nets, Adam with the step schedule, losses, logging (progress bar + JSONL),
// atomic checkpoints, resume, SIGINT / SIGTERM (save and stop), NaN/Inf guard, wall-clock budget and per-epoch
// validation.
#pragma once
#include <limits>
#include <string>
#include <vector>

#include "train/communicator.h"
#include "train/train_config.h"
#include "train/validation.h"

namespace nb {

struct TrainResult {
  long long steps = 0;                         // steps done when the run ended
  bool interrupted = false;                    // stopped by SIGINT (Ctrl-C) or SIGTERM, after saving a checkpoint
  int stop_signal = 0;                         // that signal (0: not interrupted)
  std::vector<double> losses;                  // mean total loss of every log interval
  std::vector<SequenceValidation> validation;  // the last validation, one per validated sequence
  long long best_step = -1;                    // data.select_sequences: the step of the kept checkpoint (-1: none)
  double best_t_err_pct = std::numeric_limits<double>::quiet_NaN();  // and its mean t_err on them
};

// Runs training as configured. resume: continue from <out_dir>/checkpoint.pt (must exist).
// Throws nb::Error on bad data, a missing checkpoint or a non-finite loss (the last checkpoint stays).
// With dist.world_size > 1 this process is one rank of a data-parallel run (see README "Distributed
// training"): each rank trains on its shard with batch loader.batch_size, gradients averaged over ranks.
TrainResult train(const TrainConfig& config, bool resume, const DistributedOptions& dist = {});

// Scores the checkpoint in <out_dir> on the val and select sequences (prints and returns the results).
std::vector<SequenceValidation> validate_checkpoint(const TrainConfig& config);

// Learning rate at `step` of `total`: lr halved after every lr_halve_every * total steps.
double scheduled_lr(const TrainConfig& config, long long step, long long total);
// Image pyramid level of the temporal term at `step` of `total` (loss.coarse_to_fine; 0 = input size).
int scheduled_temporal_level(const TrainConfig& config, long long step, long long total);
// Whether the temporal and cycle terms are on at `step` of `total` (loss.temporal_starts).
bool temporal_started(const TrainConfig& config, long long step, long long total);

}  // namespace nb
