#include "backend/pose_graph/report_json.h"

#include <sstream>

#include "nb/io/atomic_file.h"
#include "nb/io/json_writer.h"

namespace nb::posegraph {

std::string report_to_json(const OptimiserReport& r) {
  std::ostringstream os;
  JsonWriter json(os);
  json.begin_object()
      .field("nodes", r.nodes)
      .field("edges", r.edges)
      .field("projected_information", r.projected_information)
      .field("init_chi2", r.init_chi2)
      .field("initial_chi2", r.initial_chi2)
      .field("final_chi2", r.final_chi2)
      .field("iterations", r.iterations)
      .field("solves", r.solves)
      .field("time_s", r.time_s)
      .field("termination", r.termination);
  json.key("rejected_loops").begin_array();
  for (const RejectedLoop& l : r.rejected_loops)
    json.begin_object().field("edge", l.edge).field("from", l.from).field("to", l.to).field("chi2", l.chi2).end_object();
  json.end_array().end_object();
  os << '\n';
  return os.str();
}

void write_report_json(const std::string& path, const OptimiserReport& report) {
  write_file_atomic(path, [&](std::ostream& os) { os << report_to_json(report); });
}

}  // namespace nb::posegraph
