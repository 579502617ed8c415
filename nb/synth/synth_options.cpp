#include "nb/synth/synth_options.h"

#include "nb/base/error.h"

namespace nb::synth {

RouteKind parse_route_kind(const std::string& name) {
  if (name == "loop") return RouteKind::loop;
  if (name == "open") return RouteKind::open;
  fail("unknown route kind '", name, "' (expected loop or open)");
}

std::string route_kind_name(RouteKind kind) { return kind == RouteKind::loop ? "loop" : "open"; }

}  // namespace nb::synth
