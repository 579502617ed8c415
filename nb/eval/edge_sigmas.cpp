#include "nb/eval/edge_sigmas.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "nb/base/error.h"
#include "nb/io/atomic_file.h"

namespace nb {
namespace {

constexpr double kMinSigma = 1e-6, kMaxSigma = 1e3;

}  // namespace

Mat6 information_from_sigmas(const Vec6& sigma, const std::string& what) {
  for (int k = 0; k < 6; ++k)
    if (!(sigma[k] > 0) || !std::isfinite(sigma[k]))
      fail("edge sigmas: the ", what, " sigma of axis ", k, " is ", sigma[k]);
  return sigma.cwiseProduct(sigma).cwiseInverse().asDiagonal();
}

Mat6 EdgeSigmas::local_information() const { return information_from_sigmas(local, "local"); }
Mat6 EdgeSigmas::loop_information() const { return information_from_sigmas(loop, "loop"); }

void write_edge_sigmas(const std::string& path, const EdgeSigmas& s) {
  nlohmann::json j;
  j["order"] = "tx ty tz (m) rx ry rz (rad): RMS of log(T_measured^-1 T_true)";
  j["local"] = std::vector<double>(s.local.data(), s.local.data() + 6);
  j["loop"] = std::vector<double>(s.loop.data(), s.loop.data() + 6);
  j["local_edges"] = s.local_edges;
  j["loop_edges"] = s.loop_edges;
  if (!s.export_id.empty()) j["export_id"] = s.export_id;
  write_file_atomic(path, [&](std::ostream& os) { os << j.dump(2) << "\n"; });
}

EdgeSigmas read_edge_sigmas(const std::string& path) {
  if (!std::filesystem::is_regular_file(path))
    fail(path, ": not a file (write the edge sigmas with nb_export --calibrate)");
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
      // A micrometre (microradian) to a kilometre (1000 rad): beyond, the information is 0 or overflows.
      if (!((*v)[k] >= kMinSigma && (*v)[k] <= kMaxSigma))
        fail(path, ": key '", key, "' axis ", k, " is ", (*v)[k], " (a sigma in ", kMinSigma, "-", kMaxSigma, ")");
    }
  }
  for (const auto& [key, n] : {std::pair{"local_edges", &s.local_edges}, std::pair{"loop_edges", &s.loop_edges}}) {
    if (!j.contains(key)) continue;
    if (!j[key].is_number_unsigned()) fail(path, ": key '", key, "' is ", j[key].dump(), ", not a count");
    *n = j[key].get<size_t>();
  }
  if (j.contains("export_id")) {
    if (!j["export_id"].is_string()) fail(path, ": key 'export_id' is ", j["export_id"].dump(), ", not a string");
    s.export_id = j["export_id"].get<std::string>();
  }
  return s;
}

}  // namespace nb
