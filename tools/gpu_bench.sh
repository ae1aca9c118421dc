#!/usr/bin/env bash
# One GPU session's measurements (docs/performance.md). Writes JSON files under ${OUT:-/tmp/gpu_out}.
#   PARTS="synth validate mixed bench"  which parts to run (default: all, in this order)
# synth:    the README's main command scaled to 105k grasps, twice (cold and warm kernel cache; per-stage timings_s in
#           the JSON), then dataset stats
# validate: tools/bench_validate.py: the box grasp at several worlds per simulation with short phases, the contact
#           probe and the full test on Shadow grasps of the 105k dataset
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
  # Twice on the same machine: the first run pays first-use kernel compilation (a fresh machine has a cold cache),
  # the second is the steady-state number.
  for run in cold warm; do
    SECONDS=0
    timeout 200 python -m adfg_warp.cli synth --device cuda:0 --category all --objects 7 --scales 15 --grasps 200 \
        --out /tmp/big_$run.h5 --overwrite --json --no-progress > "$OUT/synth_100k_$run.json" 2> "$OUT/synth_100k_$run.err"
    echo "synth ($run cache) wall incl. start-up: ${SECONDS} s" | tee -a "$OUT/synth_100k_$run.json"
    tail -2 "$OUT/synth_100k_$run.json"; tail -3 "$OUT/synth_100k_$run.err"
  done
  ln -sf /tmp/big_warm.h5 /tmp/big.h5
  timeout 30 python -m adfg_warp.cli dataset stats /tmp/big.h5 --json > "$OUT/stats_100k.json" 2>&1
  tail -c 600 "$OUT/stats_100k.json"; echo ;;
validate)
  # The box grasp stages ~90 triangle pairs per world (contact_probe): a budget of 128 allows 8,191 worlds.
  SHORT="--set six_axis.settle_time=0.1 --set six_axis.phase_time=0.05 --set six_axis.triangle_pairs_per_world=128"
  # The first call compiles the Newton + mujoco_warp kernels (~1 min on a CPU; give it time), all output is kept.
  timeout ${VTIMEOUT:-400} python tools/bench_validate.py --device cuda:0 --grasps 8000 --worlds ${VWORLDS:-64,512,2048,8000} \
      $SHORT > "$OUT/validate_short.log" 2>&1; grep '^{' "$OUT/validate_short.log"; grep -v '^{' "$OUT/validate_short.log" | tail -5
  if [ -f /tmp/big.h5 ]; then
    timeout ${VTIMEOUT:-400} python tools/bench_validate.py --device cuda:0 --data /tmp/big.h5 --grasps 64 --worlds 8,63 \
        --probe 5 > "$OUT/validate_probe.log" 2>&1; grep '^{' "$OUT/validate_probe.log"
    timeout ${VFULL_TIMEOUT:-300} python tools/bench_validate.py --device cuda:0 --data /tmp/big.h5 --grasps ${VFULL:-2048} \
        > "$OUT/validate_data.log" 2>&1; grep '^{' "$OUT/validate_data.log"; grep -v '^{' "$OUT/validate_data.log" | tail -5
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
