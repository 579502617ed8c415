#!/usr/bin/env bash
# Makes the DEBS folder that scripts/gpu_check.sh takes, on a Debian 12 machine with network: the -dev
# packages the training-only build needs, plus the run-time libraries they load that a CUDA/PyTorch
# machine lacks, downloaded with apt-get and unpacked with dpkg -x (docs and manuals dropped).
# OpenCV's imgcodecs loads GDAL and ~130 other libraries: the folder is ~205 MB, ~58 MB as tar.xz (xz -1).
# Usage: scripts/gpu_debs.sh DEBS
set -euo pipefail
[ $# -eq 1 ] || { sed -n 2,6p "$0"; exit 2; }
out="$(mkdir -p "$1" && cd "$1" && pwd)"
dev=(libeigen3-dev libyaml-cpp-dev libcli11-dev nlohmann-json3-dev libgloo-dev libopencv-core-dev
     libopencv-imgproc-dev libopencv-imgcodecs-dev)
# The run-time closure, as this machine resolves it (glibc and libstdc++ are on every machine).
libs=$(for l in /usr/lib/x86_64-linux-gnu/libopencv_imgcodecs.so.406 /usr/lib/x86_64-linux-gnu/libyaml-cpp.so.0.7; do
         ldd "$l" | awk '/=>/ {print $3}'; done | sort -u | grep -v -E 'lib(c|m|stdc\+\+|gcc_s|pthread|dl|rt)\.so')
# Merged /usr: a package may have registered the file under /lib instead of /usr/lib.
owner() { dpkg -S "$1" 2>/dev/null || dpkg -S "${1#/usr}" 2>/dev/null || { echo "$0: no package owns $1" >&2; exit 1; }; }
runtime=$(for l in $libs; do owner "$(readlink -f "$l")" | cut -d: -f1; done | sort -u)
work="$(mktemp -d)"
(cd "$work" && apt-get download "${dev[@]}" libopencv-core406 libopencv-imgproc406 libopencv-imgcodecs406 \
   libyaml-cpp0.7 $runtime > /dev/null)
for deb in "$work"/*.deb; do dpkg -x "$deb" "$out"; done
rm -rf "$work" "$out/usr/share/doc" "$out/usr/share/man"
find "$out" -name "*.a" -delete  # the build links the shared libraries
echo "gpu_debs: $(ls "$out"/usr/lib/x86_64-linux-gnu | wc -l) files in $out/usr/lib/x86_64-linux-gnu, $(du -sh "$out" | cut -f1)"
