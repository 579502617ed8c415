#include "nb/eval/edge_sigmas.h"

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "nb/base/error.h"
#include "nb/io/atomic_file.h"

namespace nb {
namespace {

Mat6 information(const Vec6& sigma, const char* kind) {
  for (int k = 0; k < 6; ++k)
    if (!(sigma[k] > 0) || !std::isfinite(sigma[k])) fail("edge sigmas: the ", kind, " sigma of axis ", k, " is ", sigma[k]);
  return sigma.cwiseProduct(sigma).cwiseInverse().asDiagonal();
}

}  // namespace

Mat6 EdgeSigmas::local_information() const { return information(local, "local"); }
Mat6 EdgeSigmas::loop_information() const { return information(loop, "loop"); }

void write_edge_sigmas(const std::string& path, const EdgeSigmas& s) {
  nlohmann::json j;
  j["order"] = "tx ty tz (m) rx ry rz (rad): RMS of log(T_measured^-1 T_true)";
  j["local"] = std::vector<double>(s.local.data(), s.local.data() + 6);
  j["loop"] = std::vector<double>(s.loop.data(), s.loop.data() + 6);
  j["local_edges"] = s.local_edges;
  j["loop_edges"] = s.loop_edges;
  write_file_atomic(path, [&](std::ostream& os) { os << j.dump(2) << "\n"; });
}

EdgeSigmas read_edge_sigmas(const std::string& path) {
  std::ifstream in(path);
  if (!in) fail(path, ": cannot read the edge sigmas (write them with nb_export --calibrate)");
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  if (j.is_discarded() || !j.is_object()) fail(path, ": not JSON");
  EdgeSigmas s;
  for (const auto& [key, v] : {std::pair{"local", &s.local}, std::pair{"loop", &s.loop}}) {
    if (!j.contains(key) || !j[key].is_array() || j[key].size() != 6) fail(path, ": key '", key, "' must be 6 numbers");
    for (int k = 0; k < 6; ++k) {
      if (!j[key][k].is_number()) fail(path, ": key '", key, "' must be 6 numbers");
      (*v)[k] = j[key][k].get<double>();
    }
  }
  s.local_edges = j.value("local_edges", size_t{0});
  s.loop_edges = j.value("loop_edges", size_t{0});
  return s;
}

}  // namespace nb
