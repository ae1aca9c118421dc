#!/usr/bin/env bash
# One GPU session's measurements (docs/performance.md). Writes JSON files under ${OUT:-/tmp/gpu_out}.
#   PARTS="synth validate mixed bench"  which parts to run (default: all, in this order)
# synth:    the README's main command scaled to 105k grasps (per-stage timings_s in its JSON), then dataset stats
# validate: tools/bench_validate.py: the box grasp at several worlds per simulation with short phases, then the
#           full test on Shadow grasps of the 105k dataset
# mixed:    tools/bench_synth.py stages and step profile on a 16,384-grasp batch over 82 objects (as a unit holds)
# bench:    tools/bench_synth.py with the PyTorch reference (BENCH_ARGS overrides its reference options)
set -u
OUT=${OUT:-/tmp/gpu_out}
PARTS=${PARTS:-synth validate mixed bench}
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
  timeout ${VTIMEOUT:-200} python tools/bench_validate.py --device cuda:0 --grasps 8192 --worlds ${VWORLDS:-64,512,2048,8192} \
      $SHORT 2>&1 | grep '^{' | tee "$OUT/validate_short.jsonl"
  if [ -f /tmp/big.h5 ]; then
    timeout ${VFULL_TIMEOUT:-150} python tools/bench_validate.py --device cuda:0 --data /tmp/big.h5 --grasps ${VFULL:-2048} \
        --worlds ${VFULL:-2048} 2>&1 | grep '^{' | tee "$OUT/validate_data.jsonl"
  fi ;;
mixed)
  timeout 150 python tools/bench_synth.py --device cuda:0 --grasps 16384 --mixed ${MIXED:-82} --no-torch --no-e2e \
      --repeat 3 --json-out "$OUT/bench_mixed.json" > "$OUT/bench_mixed.txt" 2>&1
  tail -22 "$OUT/bench_mixed.txt" ;;
bench)
  timeout 190 python tools/bench_synth.py --device cuda:0 --grasps 16384 ${BENCH_ARGS:---torch-grasps 2048 --torch-steps 3} \
      --repeat 3 --json-out "$OUT/bench.json" > "$OUT/bench.txt" 2>&1
  tail -40 "$OUT/bench.txt" ;;
esac
done
if [ -n "${WARP_CACHE_PATH:-}" ] && [ -d "$WARP_CACHE_PATH" ]; then
  tar czf "$OUT/warpcache.tgz" -C "$(dirname "$WARP_CACHE_PATH")" "$(basename "$WARP_CACHE_PATH")"; ls -la "$OUT/warpcache.tgz"
fi
