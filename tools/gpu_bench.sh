#!/usr/bin/env bash
# One GPU session's measurements (docs/performance.md). Writes logs and JSON under ${OUT:-/tmp/gpu_out}.
#   PARTS="synth validate mixed bench"  which parts to run (default: all, in this order; also vcompare)
# synth:    the README's main command scaled to 105k grasps, twice (cold and warm kernel cache; per-stage timings_s in
#           the JSON), then dataset stats
# validate: vbox then vdata. vbox: tools/bench_validate.py on the box grasp at several worlds per simulation with
#           short phases (the first call also compiles Newton + mujoco_warp). vdata: Shadow grasps of /tmp/big.h5
#           (synthesized here if missing): contact probe, then the full test with and without deterministic contacts
#           and with a decimated collider
# mixed:    tools/bench_synth.py stages and step profile on a 16,384-grasp batch over 82 objects (as a unit holds)
# bench:    tools/bench_synth.py with the PyTorch reference (BENCH_ARGS overrides its reference options)
# vcompare: `adfg-warp validate --redo` of a copy of VREF (a dataset validated on the CPU), verdicts compared
# vsdf:     collider A/B: copies of VAB (mesh-validated datasets) validated with collider sdf, verdicts compared;
#           sdf throughput beside a short mesh figure
# vbig:     VBIG_SIZE synthesized, then all accepted grasps validated with collider sdf (the 100k-grasp target)
# Kernel cache: export WARP_CACHE_PATH=$PWD/.warpcache (carried in: built ahead of time on a CPU machine by
# tools/aot_cache.py, or brought back by an earlier call) and set RETURN_CACHE=1 on the last call to get the compiled
# modules back in pieces.
# Sizes are variables so that a CPU dry run checks the script in a minute:
#   DEVICE=cpu SYNTH_SIZE="--category drill --objects 1 --scales 2 --grasps 2" VBOX=4 VWORLDS=2,4 VDATA=4 \
#   MIXED_GRASPS=32 MIXED=3 PARTS="synth validate mixed" SHORT_TIMES="0.02 0.01" VDW=4 \
#   VDATA_SET="--set six_axis.settle_time=0.02 --set six_axis.phase_time=0.01" bash tools/gpu_bench.sh
set -u
OUT=${OUT:-/tmp/gpu_out}
DEVICE=${DEVICE:-cuda:0}
PARTS=${PARTS:-synth validate mixed bench}
SYNTH_SIZE=${SYNTH_SIZE:---category all --objects 7 --scales 15 --grasps 200}
read -r SETTLE PHASE <<< "${SHORT_TIMES:-0.1 0.05}"
mkdir -p "$OUT"
# Extra wheels the device bundle lacks (e.g. fast-simplification for six_axis.collider_max_faces), carried in .gpudata
if ls .gpudata/*.whl > /dev/null 2>&1 && [ -d /tmp/site ]; then
  python3 -m pip install -q --no-index --no-deps --no-compile --upgrade --target /tmp/site .gpudata/*.whl
fi
if command -v nvidia-smi > /dev/null; then
  nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv > "$OUT/gpu.csv" 2>&1; cat "$OUT/gpu.csv"
fi
for part in $PARTS; do
case $part in
synth)
  # Twice on the same machine: the first run pays first-use kernel compilation (a fresh machine has a cold cache),
  # the second is the steady-state number.
  for run in cold warm; do
    SECONDS=0
    timeout ${STIMEOUT:-200} python -m adfg_warp.cli synth --device "$DEVICE" $SYNTH_SIZE \
        --out /tmp/big_$run.h5 --overwrite --json --no-progress > "$OUT/synth_$run.json" 2> "$OUT/synth_$run.err"
    echo "synth ($run cache) wall incl. start-up: ${SECONDS} s" | tee -a "$OUT/synth_$run.json"
    tail -2 "$OUT/synth_$run.json"; tail -3 "$OUT/synth_$run.err"
  done
  ln -sf /tmp/big_warm.h5 /tmp/big.h5
  timeout 60 python -m adfg_warp.cli dataset stats /tmp/big.h5 --json > "$OUT/stats.json" 2>&1
  tail -c 600 "$OUT/stats.json"; echo ;;
validate|vbox|vdata)
  if [ "$part" != vdata ]; then
  # The box grasp stages ~90 triangle pairs per world at first contact and more while squeezing (128 overflowed):
  # a budget of 256 allows 4,095 worlds with deterministic contacts. The first simulation compiles Newton + mujoco_warp.
  SHORT="--set six_axis.settle_time=$SETTLE --set six_axis.phase_time=$PHASE --set six_axis.triangle_pairs_per_world=256"
  SECONDS=0
  timeout ${VTIMEOUT:-400} python tools/bench_validate.py --device "$DEVICE" --grasps ${VBOX:-4000} \
      --worlds ${VWORLDS:-64,512,2048,4000} $SHORT > "$OUT/validate_box.log" 2>&1
  echo "box sweep wall incl. start-up and compilation: ${SECONDS} s" | tee -a "$OUT/validate_box.log"
  grep '^{' "$OUT/validate_box.log"; grep -v '^{' "$OUT/validate_box.log" | tail -5
  fi
  if [ "$part" != vbox ]; then
  VFILE=${VFILE:-/tmp/big.h5}  # or a carried dataset (e.g. .gpudata/ref58.h5), which saves the synthesis here
  if [ ! -f "$VFILE" ]; then  # a fresh machine: a small Shadow dataset to validate
    timeout 300 python -m adfg_warp.cli synth --device "$DEVICE" --category drill --objects 1 --scales 1 \
        --grasps ${VDATA:-2048} --out "$VFILE" --overwrite --json --no-progress > "$OUT/synth_vdata.json" 2>&1
    tail -2 "$OUT/synth_vdata.json"
  fi
  # Real Shadow grasps (the dataset's most common object, full-length test): contact load, then throughput with
  # deterministic contacts (63 worlds per simulation at the default budget) and without (any number of worlds), and
  # with the decimated collider. VCONFIGS replaces the list (';'-separated bench_validate argument sets).
  NODET="--set six_axis.deterministic=false"
  VCONFIGS=${VCONFIGS:-"--worlds 8,63 --probe 5;--worlds 512,${VDW:-2048} --probe 5 $NODET;--worlds 63;\
--worlds 512,${VDW:-2048} $NODET;--worlds ${VDW:-2048} $NODET --set six_axis.collider_max_faces=5000"}
  IFS=';' read -r -a configs <<< "$VCONFIGS"
  for args in "${configs[@]}"; do
    SECONDS=0
    echo "== bench_validate --data $VFILE --grasps ${VDW:-2048} $args" >> "$OUT/validate_data.log"
    timeout ${VTIMEOUT:-400} python tools/bench_validate.py --device "$DEVICE" --data "$VFILE" \
        --grasps ${VDW:-2048} $args ${VDATA_SET:-} >> "$OUT/validate_data.log" 2>&1
    echo "   wall ${SECONDS} s" >> "$OUT/validate_data.log"
  done
  grep -v "^\s*$" "$OUT/validate_data.log" | grep -v Warning | tail -30
  fi ;;
vcompare)
  # GPU verdicts against the CPU's on the same grasps: VREF is a dataset validated on the CPU (carried in, e.g. the
  # 58 Shadow grasps of docs/validation.md's collider A/B); a copy is validated again here with `adfg-warp validate
  # --redo`, the real command (mixed objects per simulation, default config), and tools/compare_validation.py
  # counts the verdicts that agree.
  VREF=${VREF:-.gpudata/ref58.h5}
  cp "$VREF" /tmp/vcmp.h5
  SECONDS=0
  timeout ${VTIMEOUT:-400} python -m adfg_warp.cli validate /tmp/vcmp.h5 --device "$DEVICE" --redo --json \
      ${VCMP_SET:-} > "$OUT/vcompare.json" 2> "$OUT/vcompare.err"
  echo "validate wall incl. start-up: ${SECONDS} s" | tee -a "$OUT/vcompare.json"
  tail -2 "$OUT/vcompare.json"; grep -v Warning "$OUT/vcompare.err" | tail -4
  python tools/compare_validation.py "$VREF" /tmp/vcmp.h5 | tee "$OUT/vcompare_agree.json" ;;
vsdf)
  # Collider A/B (issue 14): the carried datasets VAB (validated with `collider: mesh` on this GPU kind) validated
  # again with `collider: sdf`, verdicts compared; then sdf throughput (tools/bench_validate.py, one object, tiled)
  # beside a short mesh figure of the same run; then VBIG grasps of a fresh synthesis validated end to end.
  for ref in ${VAB:-.gpudata/ab_shadow.h5 .gpudata/ab_allegro.h5}; do
    name=$(basename "$ref" .h5); cp "$ref" /tmp/sdf_$name.h5; chmod u+w /tmp/sdf_$name.h5
    SECONDS=0
    timeout ${VTIMEOUT:-300} python -m adfg_warp.cli validate /tmp/sdf_$name.h5 --device "$DEVICE" --all --redo \
        --json --set six_axis.collider=sdf ${VSDF_SET:-} > "$OUT/vsdf_$name.json" 2> "$OUT/vsdf_$name.err"
    echo "validate sdf $name wall incl. start-up: ${SECONDS} s" | tee -a "$OUT/vsdf_$name.json"
    tail -2 "$OUT/vsdf_$name.json"; grep -v Warning "$OUT/vsdf_$name.err" | tail -3
    python tools/compare_validation.py "$ref" /tmp/sdf_$name.h5 --detail | tee "$OUT/vsdf_agree_$name.json"
    cp /tmp/sdf_$name.h5 "$OUT/"
  done
  IFS=';' read -r -a benches <<< "${VSDF_BENCH:-"--grasps 4096 --worlds 1024,4096 --set six_axis.collider=sdf;--grasps 256 --worlds 63"}"
  for args in "${benches[@]}"; do
    echo "== bench_validate --data ${VAB%% *} $args" | tee -a "$OUT/vsdf_bench.log"
    timeout ${VTIMEOUT:-300} python tools/bench_validate.py --device "$DEVICE" --data "${VAB%% *}" $args \
        ${VSDF_SET:-} >> "$OUT/vsdf_bench.log" 2>&1
    grep '^{' "$OUT/vsdf_bench.log" | tail -2
  done ;;
vbig)
  # A user's run: VBIG_SIZE synthesized, then `adfg-warp validate --device cuda:0` of all accepted grasps with sdf.
  SECONDS=0
  timeout ${STIMEOUT:-200} python -m adfg_warp.cli synth --device "$DEVICE" ${VBIG_SIZE:---category all --objects 7 --scales 15 --grasps 200} \
      --out /tmp/vbig.h5 --overwrite --json --no-progress > "$OUT/vbig_synth.json" 2> "$OUT/vbig_synth.err"
  echo "synth wall ${SECONDS} s" | tee -a "$OUT/vbig_synth.json"; tail -2 "$OUT/vbig_synth.json"
  SECONDS=0
  timeout ${VTIMEOUT:-400} python -m adfg_warp.cli validate /tmp/vbig.h5 --device "$DEVICE" ${VBIG_ALL:-} --json \
      --set six_axis.collider=sdf ${VSDF_SET:-} > "$OUT/vbig_validate.json" 2> "$OUT/vbig_validate.err"
  echo "validate sdf wall incl. start-up: ${SECONDS} s" | tee -a "$OUT/vbig_validate.json"
  tail -2 "$OUT/vbig_validate.json"; grep -v Warning "$OUT/vbig_validate.err" | tail -3 ;;
mixed)
  timeout 150 python tools/bench_synth.py --device "$DEVICE" --grasps ${MIXED_GRASPS:-16384} --mixed ${MIXED:-82} \
      --no-torch --no-e2e --repeat 3 --json-out "$OUT/bench_mixed.json" > "$OUT/bench_mixed.txt" 2>&1
  tail -22 "$OUT/bench_mixed.txt" ;;
bench)
  timeout 190 python tools/bench_synth.py --device "$DEVICE" --grasps 16384 \
      ${BENCH_ARGS:---torch-grasps 2048 --torch-steps 3} --repeat 3 --json-out "$OUT/bench.json" > "$OUT/bench.txt" 2>&1
  tail -40 "$OUT/bench.txt" ;;
esac
done
if [ -n "${WARP_CACHE_PATH:-}" ] && [ -d "$WARP_CACHE_PATH" ] && [ -n "${RETURN_CACHE:-}" ]; then
  # The compiled kernels, back in ≤ 15 MiB pieces (the device returns at most 8 files of 16 MiB): on this machine
  # `cat warpcache.tgz.part-* | tar xz` restores .warpcache, which a later call or session carries instead of
  # compiling again (validation alone compiles for more than 215 s on a fresh H100).
  tar czf - -C "$(dirname "$WARP_CACHE_PATH")" "$(basename "$WARP_CACHE_PATH")" | split -b 15m - "$OUT/warpcache.tgz.part-"
  ls -la "$OUT"/warpcache.tgz.part-*
fi
