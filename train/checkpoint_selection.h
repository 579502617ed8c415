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
// A fresh run (not --resume) removes the best/ an earlier run left in its out_dir, with or without a selection.
void remove_earlier_best(const std::string& out_dir);

class CheckpointSelection {
 public:
  // The best so far is the one in best/, if there is one (a resumed run) and it was chosen on the same
  // sequences; else the next validation replaces it.
  CheckpointSelection(std::vector<std::string> sequences, const std::string& out_dir);

  // Before training: a selection route needs ground truth and 100 m of path in its first `max_frames`
  // frames (0: all), the KITTI metric's shortest segment; nb::Error naming it otherwise.
  static void check_route(const KittiSequence& seq, size_t max_frames);
  // The mean t_err (%, no alignment) over the selection sequences in `validation`; each must be there
  // (nb::Error otherwise).
  double score(const std::vector<SequenceValidation>& validation) const;
  // Whether `score` at `step` is lower than the best so far; it then becomes the best. Ties keep the earlier.
  bool offer(long long step, double score);

  const std::string& dir() const { return dir_; }
  const std::vector<std::string>& sequences() const { return sequences_; }
  std::string names() const;  // "05,06": stored with the kept checkpoint
  long long best_step() const { return best_step_; }  // -1: none yet
  double best_score() const { return best_score_; }

 private:
  std::vector<std::string> sequences_;
  std::string dir_;
  long long best_step_ = -1;
  double best_score_ = std::numeric_limits<double>::infinity();
};

}  // namespace nb
