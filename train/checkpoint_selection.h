// The kept checkpoint: of every validation of a run, the nets with the lowest mean unaligned t_err over
// data.select_sequences (a validation split, never the held-out test routes), saved to <out_dir>/best/.
#pragma once
#include <limits>
#include <string>
#include <vector>

#include "nb/data/kitti_sequence.h"
#include "train/validation.h"

namespace nb {

// <out_dir>/best: a full checkpoint (nb_export --checkpoint, nb_train --validate / --resume read it).
std::string best_checkpoint_dir(const std::string& out_dir);
// The best/ that an earlier run left in out_dir: a fresh run (not --resume) removes it when it first saves.
void remove_earlier_best(const std::string& out_dir);

class CheckpointSelection {
 public:
  // max_frames: data.val_max_frames, part of what a score means (names()).
  CheckpointSelection(std::vector<std::string> sequences, const std::string& out_dir, int max_frames);
  // A resumed run: the best so far is the one in best/, if there is one, chosen on the same sequences and
  // not after the resumed step; else the next validation replaces it.
  void restore(long long resumed_step);

  // Before training: a selection route needs ground truth and over 100 m of path in its first `max_frames`
  // frames (0: all), the KITTI metric's shortest segment; nb::Error naming it otherwise.
  static void check_route(const KittiSequence& seq, size_t max_frames);
  // The mean t_err (%, no alignment) over the selection sequences in `validation`; each must be there
  // (nb::Error otherwise).
  double score(const std::vector<SequenceValidation>& validation) const;
  // Whether `score` at `step` is lower than the best so far; it then becomes the best. Ties keep the earlier.
  bool offer(long long step, double score);

  const std::string& dir() const { return dir_; }
  // "05,06" (sorted), "05,06, first 200 frames" with data.val_max_frames: stored with the kept checkpoint.
  std::string names() const;
  long long best_step() const { return best_step_; }  // -1: none yet
  double best_score() const { return best_score_; }

 private:
  std::vector<std::string> sequences_;
  std::string dir_;
  int max_frames_ = 0;
  long long best_step_ = -1;
  double best_score_ = std::numeric_limits<double>::infinity();
};

}  // namespace nb
