#!/usr/bin/env bash
# The torch-free core, back-end and their tests under AddressSanitizer and UndefinedBehaviorSanitizer
# (NB_WITH_TORCH=OFF, warnings as errors). Usage: scripts/sanitize.sh [build-dir]   (default: build-asan)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$root/build-asan}"
flags="-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined"
# -O1, as the sanitizers advise: quicker to build than -O3, the tests still fast.
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS_RELEASE="-O1 -DNDEBUG" \
  -DNB_WITH_TORCH=OFF -DNB_BUILD_BENCH=OFF -DNB_WERROR=ON -DCMAKE_CXX_FLAGS="$flags" \
  -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined"
cmake --build "$build" -j "$(nproc)"
cd "$build"
# Left out: RelativePoseCost.PassesCeresGradientChecker frees, in the test, Eigen matrices that Debian's libceres
# allocated (ceres::GradientChecker::ProbeResults); under the sanitizers that free reads before the block (an
# allocation-scheme mismatch with the uninstrumented library), not a fault of the project's code.
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 \
  ctest --output-on-failure -j "$(nproc)" -E 'RelativePoseCost.PassesCeresGradientChecker'

