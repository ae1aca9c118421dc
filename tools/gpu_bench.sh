#!/usr/bin/env bash
# One GPU session's measurements (docs/performance.md). Writes JSON files under ${OUT:-/tmp/gpu_out}.
#   PARTS="synth validate bench"  which parts to run (default: all three, in this order)
# synth:    the README's main command scaled to 105k grasps (per-stage timings_s in its JSON), then dataset stats
# validate: tools/bench_validate.py at several worlds-per-simulation, eager vs CUDA graph, short and full phases,
#           then `adfg-warp validate` on the first grasps of the 105k dataset
# bench:    tools/bench_synth.py with the PyTorch reference (BENCH_ARGS overrides its reference options)
set -u
OUT=${OUT:-/tmp/gpu_out}
PARTS=${PARTS:-synth validate bench}
mkdir -p "$OUT"
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv > "$OUT/gpu.csv" 2>&1
cat "$OUT/gpu.csv"
for part in $PARTS; do
case $part in
synth)
  SECONDS=0
  timeout 200 python -m adfg_warp.cli synth --device cuda:0 --category all --objects 7 --scales 15 --grasps 200 \
      --out /tmp/big.h5 --overwrite --json --no-progress > "$OUT/synth_100k.json" 2> "$OUT/synth_100k.err"
  echo "synth wall incl. start-up: ${SECONDS} s" | tee -a "$OUT/synth_100k.json"
  tail -2 "$OUT/synth_100k.json"; tail -3 "$OUT/synth_100k.err"
  timeout 30 python -m adfg_warp.cli dataset stats /tmp/big.h5 --json > "$OUT/stats_100k.json" 2>&1
  tail -c 600 "$OUT/stats_100k.json"; echo ;;
validate)
  SHORT="--set six_axis.settle_time=0.1 --set six_axis.phase_time=0.05"
  for spec in "64 false" "64 true" "512 true" "2048 true" "8192 true"; do
    set -- $spec
    timeout ${VTIMEOUT:-90} python tools/bench_validate.py --device cuda:0 --grasps $1 $SHORT \
        --set six_axis.worlds_per_batch_cuda=$1 --set six_axis.cuda_graph=$2 2>&1 | tail -1 | tee -a "$OUT/validate_short.jsonl"
  done
  timeout ${VFULL_TIMEOUT:-150} python tools/bench_validate.py --device cuda:0 --grasps ${VFULL:-2048} 2>&1 | tail -1 \
      | tee -a "$OUT/validate_full.jsonl"
  if [ -f /tmp/big.h5 ]; then
    timeout 150 python -m adfg_warp.cli validate /tmp/big.h5 --device cuda:0 --limit ${VDATA:-2048} --json \
        > "$OUT/validate_data.json" 2> "$OUT/validate_data.err"
    tail -c 800 "$OUT/validate_data.json"; tail -3 "$OUT/validate_data.err"
  fi ;;
bench)
  timeout 190 python tools/bench_synth.py --device cuda:0 --grasps 16384 ${BENCH_ARGS:---torch-grasps 2048 --torch-steps 3} \
      --repeat 3 --json-out "$OUT/bench.json" > "$OUT/bench.txt" 2>&1
  tail -40 "$OUT/bench.txt" ;;
esac
done
