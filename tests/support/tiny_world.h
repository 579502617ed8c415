// The synthetic sequence the tiny preset (configs/tiny.yaml) trains on in tests: 40 frames at 128x64,
// seed 1, written as sequence "00" under `root`. Header-only: only test groups that link nb_synth_lib use it.
#pragma once
#include <string>

#include "nb/synth/synth_writer.h"

namespace nb::test {

inline void write_tiny_sequence(const std::string& root) {
  nb::synth::SynthOptions world;
  world.width = 128;
  world.height = 64;
  world.frames = 40;
  world.seed = 1;
  world.threads = 2;
  nb::synth::generate_sequence(world, root, "00");
}

}  // namespace nb::test
