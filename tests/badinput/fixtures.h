// Valid inputs for the bad-input tests to start from (a KITTI-layout dataset, a calib, a trajectory, a
// g2o graph, a vocabulary) and the paths of the built apps; each test then breaks one thing.
#pragma once
#include <gtest/gtest.h>

#include <string>

#include "support/run_command.h"

namespace nb::test {

// Success when the command exited with `code` and its output holds `message` (and, for a failure, is a
// named error, not an "internal error" or a signal).
::testing::AssertionResult exits_with(const CommandResult& r, int code, const std::string& message);

// NB_BINARY_DIR/<relative>, e.g. app("nb/nb_eval").
std::string app(const std::string& relative);
void write_text(const std::string& path, const std::string& text);
std::string read_text(const std::string& path);

// The real calib.txt of KITTI 00-02 (P0..P3).
extern const char* const kKittiCalib;
// <dir>/data/sequences/00 with `frames` 64x32 noise images of camera 2, times.txt, calib.txt (`calib`)
// and poses/00.txt (a straight drive); returns the dataset root <dir>/data.
std::string make_dataset(const std::string& dir, int frames, const std::string& calib = kKittiCalib);
// KITTI trajectory text: `frames` poses 1 m apart along z, turning 0.5 deg a frame.
std::string kitti_trajectory(int frames);
// A 4-vertex square with a loop edge, in g2o: VERTEX_SE3:QUAT, EDGE_SE3:QUAT (information 100 I), FIX 0.
std::string small_g2o();
// A tiny vocabulary in our binary format (k 2, L 2) at `path`.
void write_small_vocabulary(const std::string& path);

}  // namespace nb::test
