#!/usr/bin/env bash
# One GPU session's measurements (docs/performance.md): synthesis benchmark with the PyTorch reference, then the
# README's main command scaled to ~100k grasps. Writes JSON files under ${OUT:-/tmp/gpu_out}.
set -u
OUT=${OUT:-/tmp/gpu_out}
mkdir -p "$OUT"
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv > "$OUT/gpu.csv" 2>&1
cat "$OUT/gpu.csv"
timeout 190 python tools/bench_synth.py --device cuda:0 --grasps 16384 ${BENCH_ARGS:---torch-grasps 2048 --torch-steps 3} \
    --repeat 3 --json-out "$OUT/bench.json" > "$OUT/bench.txt" 2>&1
tail -40 "$OUT/bench.txt"
SECONDS=0
timeout 170 python -m adfg_warp.cli synth --device cuda:0 --category all --objects 7 --scales 15 --grasps 200 \
    --out /tmp/big.h5 --overwrite --json --no-progress > "$OUT/synth_100k.json" 2> "$OUT/synth_100k.err"
echo "synth wall incl. start-up: ${SECONDS} s" | tee -a "$OUT/synth_100k.json"
tail -2 "$OUT/synth_100k.json"; tail -5 "$OUT/synth_100k.err"
timeout 30 python -m adfg_warp.cli dataset stats /tmp/big.h5 --json > "$OUT/stats_100k.json" 2>&1
tail -c 1500 "$OUT/stats_100k.json"
