#!/usr/bin/env bash
# Starts NPROC local ranks of a data-parallel nb_train run (one per GPU, or several on CPU) and waits.
# Usage: scripts/train_distributed.sh NPROC config.yaml [nb_train args...]
#   NB_TRAIN      the nb_train binary (default: build/train/nb_train)
#   MASTER_ADDR   rank 0's address as the other machines reach it (default 127.0.0.1)
#   MASTER_PORT   its rendezvous port (default 29500)
#   NODE_RANK, NNODES   this machine's index and the machine count (default 0 and 1): machine k starts
#                 ranks k*NPROC .. k*NPROC+NPROC-1 of NNODES*NPROC. A second machine joins with
#                   NNODES=2 NODE_RANK=1 MASTER_ADDR=<first machine> scripts/train_distributed.sh NPROC config.yaml
#                 (the first machine with NODE_RANK=0 and the same MASTER_ADDR, not 127.0.0.1)
#                 (same config and --set overrides on every machine; Gloo picks the interface that the
#                 host name resolves to, GLOO_SOCKET_IFNAME names another).
# On CPU each rank gets NB_THREADS intra-op threads (default: cores / NPROC). Rank 0 prints to this
# terminal, rank r > 0 to ./rank<r>.log. Ctrl-C stops every rank after the current step (rank 0 saves).
set -euo pipefail
if [ $# -lt 2 ]; then
  echo "usage: $0 NPROC config.yaml [nb_train args...]" >&2
  exit 2
fi
nproc_per_node="$1"
shift
root="$(cd "$(dirname "$0")/.." && pwd)"
train="${NB_TRAIN:-$root/build/train/nb_train}"
[ -x "$train" ] || { echo "$0: $train not found (build first: scripts/setup.sh)" >&2; exit 1; }
case "$nproc_per_node" in ''|*[!0-9]*|0) echo "$0: NPROC must be a positive integer, got '$nproc_per_node'" >&2; exit 2 ;; esac
nnodes="${NNODES:-1}"
node_rank="${NODE_RANK:-0}"
world=$((nnodes * nproc_per_node))
threads="${NB_THREADS:-$(( $(nproc) / nproc_per_node > 0 ? $(nproc) / nproc_per_node : 1 ))}"
export MASTER_ADDR="${MASTER_ADDR:-127.0.0.1}" MASTER_PORT="${MASTER_PORT:-29500}" WORLD_SIZE="$world" \
       LOCAL_WORLD_SIZE="$nproc_per_node"
if [ "$nnodes" -gt 1 ]; then
  case "$MASTER_ADDR" in
    127.*|localhost) echo "$0: NNODES=$nnodes needs MASTER_ADDR set to the first machine's address on every machine" >&2; exit 2 ;;
  esac
fi

pids=()
forward() { kill -"$1" "${pids[@]}" 2>/dev/null || true; }
trap 'forward INT' INT
trap 'forward TERM' TERM
for ((local = 0; local < nproc_per_node; ++local)); do
  rank=$((node_rank * nproc_per_node + local))
  run=(env RANK=$rank LOCAL_RANK=$local OMP_NUM_THREADS=$threads OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-passive}
       "$train" "$@" --threads "$threads")
  if [ "$rank" -eq 0 ]; then "${run[@]}" & else "${run[@]}" > "rank$rank.log" 2>&1 & fi
  pids+=($!)
done
# Wait for every rank (a trapped signal interrupts `wait`: wait again while the rank runs); the first
# rank that fails stops the others at once instead of leaving them to the --dist-timeout.
status=0
for pid in "${pids[@]}"; do
  while :; do
    wait "$pid" && s=0 || s=$?
    kill -0 "$pid" 2>/dev/null || break
  done
  if [ "$s" -ne 0 ] && [ "$status" -eq 0 ]; then
    status=$s
    forward TERM
  fi
done
exit "$status"
