#!/usr/bin/env bash
# gpu_check: the first CUDA run of nb_train, on a machine with a CUDA GPU and PyTorch 2.x but without
# the Debian -dev packages or a network. DEBS is a folder of Debian packages unpacked with `dpkg -x`
# (scripts/gpu_debs.sh DEBS makes it on a Debian machine). Configures the training-only build
# (NB_WITH_BACKEND=OFF) against PyTorch's libtorch, builds nb_synth, nb_train and bench_train, then runs
# bench_train --device cuda, a short synthetic training on CUDA, and 2 ranks with NCCL when there are 2
# GPUs, and prints one table. Budget: about 10 minutes on one H100 (the build is most of it).
# Usage: scripts/gpu_check.sh DEBS [OUT]   (OUT default /tmp/nb_gpu_check; STEPS=300 training steps)
set -euo pipefail
[ $# -ge 1 ] || { sed -n 2,8p "$0"; exit 2; }
debs="$(cd "$1" && pwd)"
out="${2:-/tmp/nb_gpu_check}"
steps="${STEPS:-300}"
root="$(cd "$(dirname "$0")/.." && pwd)"
py="${PYTHON:-python3}"
mkdir -p "$out"
log() { echo "gpu_check: $*" >&2; }

info="$("$py" -c '
import torch
print(torch.__version__, torch.version.cuda, torch.utils.cmake_prefix_path, int(torch._C._GLIBCXX_USE_CXX11_ABI), torch.cuda.device_count())')" \
  || { log "$py cannot import torch"; exit 1; }
read -r torch_version cuda_version prefix abi gpus <<< "$info"
log "PyTorch $torch_version, CUDA $cuda_version, $gpus GPU(s), C++11 ABI $abi"
[ "$cuda_version" != None ] && [ "$gpus" -ge 1 ] || { log "no CUDA GPU visible to PyTorch"; exit 1; }
# Debian's libraries use the C++11 string ABI; a libtorch built without it (pip wheels before ~2.7)
# cannot link against them: use a cxx11-abi libtorch (Torch_DIR) on such a machine.
[ "$abi" = 1 ] || { log "this PyTorch uses the pre-C++11 ABI (torch._C._GLIBCXX_USE_CXX11_ABI = False): use a cxx11-abi build"; exit 1; }
nccl_inc="$("$py" -c 'import nvidia.nccl, os; print(os.path.join(list(nvidia.nccl.__path__)[0], "include"))' 2>/dev/null || true)"

multiarch="$debs/usr/lib/x86_64-linux-gnu"
export LD_LIBRARY_PATH="$multiarch:$debs/usr/lib:${LD_LIBRARY_PATH:-}"
export CMAKE_PREFIX_PATH="$prefix;$debs/usr;$multiarch/cmake"
start=$(date +%s)
cmake -S "$root" -B "$out/build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DNB_WITH_BACKEND=OFF -DNB_BUILD_TESTS=OFF \
  -DCMAKE_CXX_FLAGS="-isystem $debs/usr/include -isystem $debs/usr/include/eigen3 -isystem $debs/usr/include/opencv4" \
  -DCMAKE_EXE_LINKER_FLAGS="-L$multiarch -Wl,-rpath-link,$multiarch" \
  ${nccl_inc:+-DNB_NCCL_INCLUDE_DIR="$nccl_inc"} > "$out/configure.log" 2>&1 || { tail -30 "$out/configure.log"; exit 1; }
grep "nb_train:" "$out/configure.log" >&2 || true
cmake --build "$out/build" --target nb_synth nb_train bench_train > "$out/build.log" 2>&1 || { tail -40 "$out/build.log"; exit 1; }
build_s=$(( $(date +%s) - start ))

"$out/build/bench/bench_train" --device cuda --steps 10 --warmup 2 --no-python > "$out/bench_train.txt" 2>&1 \
  || { cat "$out/bench_train.txt"; exit 1; }
data="$out/data"
for s in "00 1 600" "01 2 600" "10 11 300"; do
  set -- $s
  [ -d "$data/sequences/$1" ] || "$out/build/nb/nb_synth" --out "$data" --seq "$1" --seed "$2" --frames "$3" \
    --width 256 --height 64 $([ "$1" = 10 ] && echo "--route open") > "$out/synth_$1.log" 2>&1
done
train_args=("$root/configs/synth.yaml" --set "data.root=$data" --set 'data.train_sequences=["00","01"]'
            --set 'data.val_sequences=["10"]' --set 'data.select_sequences=[]' --set device=cuda --set "optim.max_steps=$steps" --set max_minutes=4
            --set loader.workers=4)
"$out/build/train/nb_train" "${train_args[@]}" --set "out_dir=$out/train1" > "$out/train1.log" 2>&1 \
  || { tail -20 "$out/train1.log"; exit 1; }
two=""
if [ "$gpus" -ge 2 ]; then
  NB_TRAIN="$out/build/train/nb_train" MASTER_PORT=29531 "$root/scripts/train_distributed.sh" 2 "${train_args[@]}" \
    --set "out_dir=$out/train2" --backend nccl > "$out/train2.log" 2>&1 || { tail -20 "$out/train2.log"; exit 1; }
  two="$out/train2/log.jsonl"
fi

"$py" - "$out" "$build_s" "$two" <<'PY'
import json, re, sys
out, build_s, two = sys.argv[1], sys.argv[2], sys.argv[3]
def rate(path):
    rows = [json.loads(l) for l in open(path) if '"train"' in l]
    a, b = rows[0], rows[-1]
    return (b["step"] - a["step"]) / ((b["minutes"] - a["minutes"]) * 60), rows[-1]
print(f"build (nb_synth, nb_train, bench_train): {build_s} s")
print(open(f"{out}/bench_train.txt").read().strip())
r1, last1 = rate(f"{out}/train1/log.jsonl")
val = [json.loads(l) for l in open(f"{out}/train1/log.jsonl") if '"val"' in l]
print(f"{'run':<34}{'steps/s':>9}{'images/s':>10}  last loss  val t_err (7-DoF)")
v = f"{val[-1]['t_err_pct']:.1f}% ({val[-1]['t_err_7dof_pct']:.1f}%)" if val else "-"
print(f"{'synth.yaml, 1 GPU':<34}{r1:>9.2f}{r1 * 16:>10.1f}  {last1['loss']:.4f}     {v}")
if two:
    r2, last2 = rate(two)
    print(f"{'synth.yaml, 2 GPUs (NCCL)':<34}{r2:>9.2f}{r2 * 32:>10.1f}  {last2['loss']:.4f}     efficiency {r2 / r1:.0%}")
PY
