// How far the pose net's edges are from the ground truth, per edge kind: the per-axis RMS of the residual
// log(T_measured^-1 T_true) ([t; w], metres and radians), and its JSON file beside an exported model
// (written by nb_export --calibrate, read by nb_infer --information calibrated).
#pragma once
#include <string>

#include "nb/geometry/se3.h"

namespace nb {

struct EdgeSigmas {
  Vec6 local = Vec6::Zero(), loop = Vec6::Zero();  // RMS residual per axis of window edges / crossed loop edges
  size_t local_edges = 0, loop_edges = 0;          // residuals behind each
  std::string export_id;  // the export whose nets were calibrated (nb_export; "" in older files)
  // diag(1 / sigma^2); an axis with sigma 0 (no residuals) is an error naming the kind.
  Mat6 local_information() const;
  Mat6 loop_information() const;
};

// diag(1 / sigma^2) of per-axis standard deviations ([t; w], metres and radians): the one formula for every
// edge's information. A sigma that is not positive and finite is an error naming `what`.
Mat6 information_from_sigmas(const Vec6& sigma, const std::string& what);

void write_edge_sigmas(const std::string& path, const EdgeSigmas& sigmas);
// nb::Error naming the file and key when missing or malformed.
EdgeSigmas read_edge_sigmas(const std::string& path);

}  // namespace nb
