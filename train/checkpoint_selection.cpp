#include "train/checkpoint_selection.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>

#include "nb/base/error.h"
#include "train/checkpoint.h"

namespace nb {

std::string best_checkpoint_dir(const std::string& out_dir) {
  return (std::filesystem::path(out_dir) / "best").string();
}

void remove_earlier_best(const std::string& out_dir) {
  const std::string dir = best_checkpoint_dir(out_dir);
  if (!std::filesystem::exists(dir)) return;
  std::cerr << "nb_train: removing " << dir << " (the kept checkpoint of an earlier run in this out_dir)\n";
  std::filesystem::remove_all(dir);
}

CheckpointSelection::CheckpointSelection(std::vector<std::string> sequences, const std::string& out_dir, int max_frames)
    : sequences_(std::move(sequences)), dir_(best_checkpoint_dir(out_dir)), max_frames_(max_frames) {
  std::sort(sequences_.begin(), sequences_.end());
}

void CheckpointSelection::restore(long long resumed_step) {
  if (!std::filesystem::exists(checkpoint_path(dir_))) return;
  const TrainState kept = read_checkpoint_state(dir_);
  const auto replaced = [&](const std::string& why) {
    std::cerr << "nb_train: " << checkpoint_path(dir_) << " " << why << ": the next validation replaces it\n";
  };
  if (kept.selection_sequences != names())
    return replaced("was chosen on '" + kept.selection_sequences + "', this run selects on '" + names() + "'");
  if (!std::isfinite(kept.selection_t_err_pct)) return replaced("has no finite selection figure");
  if (kept.step > resumed_step)
    return replaced("is of step " + std::to_string(kept.step) + ", after the resumed step " +
                    std::to_string(resumed_step));
  best_step_ = kept.step;
  best_score_ = kept.selection_t_err_pct;
}

void CheckpointSelection::check_route(const KittiSequence& seq, size_t max_frames) {
  const size_t n = max_frames > 0 ? std::min(max_frames, seq.poses().size()) : seq.poses().size();
  const double path = se3::path_length_m(seq.poses(), n);
  if (path <= 100)
    fail("data.select_sequences: sequence ", seq.name(), " has ", path, " m of ground-truth path in ", n,
         " frames; a selection route needs more than 100 m (the KITTI metric's shortest segment)");
}

double CheckpointSelection::score(const std::vector<SequenceValidation>& validation) const {
  double sum = 0;
  for (const auto& name : sequences_) {
    const auto it =
        std::find_if(validation.begin(), validation.end(), [&](const auto& v) { return v.sequence == name; });
    if (it == validation.end()) fail("checkpoint selection: sequence ", name, " was not validated");
    sum += it->none.t_err_pct;
  }
  return sum / static_cast<double>(sequences_.size());
}

bool CheckpointSelection::offer(long long step, double score) {
  if (!(score < best_score_)) return false;  // NaN is never the best
  best_step_ = step;
  best_score_ = score;
  return true;
}

std::string CheckpointSelection::names() const {
  std::string s;
  for (const auto& name : sequences_) s += (s.empty() ? "" : ",") + name;
  return max_frames_ > 0 ? s + ", first " + std::to_string(max_frames_) + " frames" : s;
}

}  // namespace nb
