#!/usr/bin/env bash
# Device job: fig11 end to end, cold (an empty compilation cache each), under XLA GPU flag sets that
# may cut compile time, each with its episode-by-episode agreement with study_h100's fig11, most
# needed first: fig11 with the default flags, `bugjax reproduce` cold and warm, fig11 with XLA's
# autotuning off, then `bench sweep` of the scale batch (65,536 episodes, no MuJoCo C). Summary in $OUT/levers.txt, sweeps (no caches) in $OUT/levers.tgz.
# usage: levers.sh TOTAL_DEADLINE
t0=$(date +%s); total=$1
left() { echo $(( total - ($(date +%s) - t0) )); }
source tools/device/setup.sh || exit 1
mkdir -p /tmp/l
timed() {  # timed NAME NEED CMD...: CMD (a fresh process) if NEED s are left; its log in /tmp/l/NAME.log
  local name=$1 need=$2; shift 2
  [ $(left) -lt $need ] && { echo "$name skipped: $(left) s left" | tee -a $OUT/levers.txt; return 1; }
  local s=$(date +%s.%N)
  timeout $(( $(left) - 15 )) "$@" > /tmp/l/$name.log 2>&1; local rc=$?
  echo "$name rc $rc wall $(python3 -c "import time; print(round(time.time() - $s, 1))") s" | tee -a $OUT/levers.txt
  tr '\r' '\n' < /tmp/l/$name.log | grep -v '^\s*$' | tail -n 6
  return $rc
}
fig11() {  # fig11 NAME XLA_FLAGS
  timed fig11_$1 80 env XLA_FLAGS="$2" BUGJAX_CACHE_DIR=/tmp/l/cache_$1 python3 -m bugjax sweep fig11_odometry \
    --out /tmp/l/fig11_$1 --chunk-size 6000 &&
    python3 experiments/compare_sweeps.py /tmp/l/fig11_$1 experiments/results/study_h100/sweeps/fig11_odometry \
      --json /tmp/l/compare_$1.json 2>&1 | tail -n 4 | tee -a $OUT/levers.txt
}
fig11 default ""
timed reproduce_cold 110 env BUGJAX_CACHE_DIR=/tmp/l/cache_rep python3 -m bugjax reproduce --out /tmp/l/rep_cold &&
  timed reproduce_warm 60 env BUGJAX_CACHE_DIR=/tmp/l/cache_rep python3 -m bugjax reproduce --out /tmp/l/rep_warm
fig11 autotune0 "--xla_gpu_autotune_level=0"
timed bench_scale 120 python3 -m bugjax bench sweep --config experiments/scale.toml --sample 65536 \
  --chunk-size 65536 --no-mujoco --no-compile-cache --json /tmp/l/bench_scale_gpu.json
tar czf $OUT/levers.tgz -C /tmp/l --exclude 'cache_*' . 2>/dev/null; ls -la $OUT
