#!/usr/bin/env bash
# Device job, one call: the CPU baseline and the GPU targets on one machine, most needed first, each
# step only if the time it needs is left (then under a timeout of what is left):
# 1) `bench sweep` of fig11: MJX on the GPU beside MuJoCo C in 16 single-threaded processes, one
#    episode at a time and in lockstep batches of 32 (the best CPU path);
# 2) fig11 end to end with an empty compilation cache (a fresh process, timed from its start) and
#    its episode-by-episode agreement with study_h100's fig11 (experiments/compare_sweeps.py);
# 3) `bench sweep` of the scale sweep's first 65,536 episodes as one chunk on the GPU, without the
#    cold/warm compile probe that ran it past its step (the rate at
#    the scale batch, and the 600k run projected from it);
# 4) `bugjax reproduce` cold (empty cache), then warm (the cache it filled, a new folder);
# 5) the physics floor's GPU timing.
# Everything goes to /tmp/final, tarred to $OUT/final.tgz (a call brings back at most 8 files);
# the step summary also to $OUT/final.txt.
# usage: final.sh TOTAL_DEADLINE
t0=$(date +%s); total=$1
left() { echo $(( total - ($(date +%s) - t0) )); }
source tools/device/setup.sh || exit 1
BACK=$OUT; OUT=/tmp/final; mkdir -p $OUT /tmp/t
step() {  # step NAME NEED CMD...: CMD (a fresh process) if NEED s are left, its log in $OUT/NAME.log
  local name=$1 need=$2; shift 2
  [ $(left) -lt $need ] && { echo "$name skipped: $(left) s left" | tee -a $OUT/final.txt; return 1; }
  local s=$(date +%s.%N)
  timeout $(( $(left) - 12 )) "$@" > $OUT/$name.log 2>&1; local rc=$?
  echo "$name rc $rc wall $(python3 -c "import time; print(round(time.time() - $s, 1))") s" | tee -a $OUT/final.txt
  tr '\r' '\n' < $OUT/$name.log | grep -v '^\s*$' | tail -n 12
  return $rc
}
step bench_fig11 160 python3 -m bugjax bench sweep --config fig11_odometry --processes 16 --cpu-sample 256 \
  --mujoco-batch 1,32 --json $OUT/bench_fig11_gpu.json
step fig11_cold 90 env BUGJAX_CACHE_DIR=/tmp/t/cache_fig11 python3 -m bugjax sweep fig11_odometry --out /tmp/t/fig11 \
  --chunk-size 6000 --quiet &&
  step compare_fig11 15 python3 experiments/compare_sweeps.py /tmp/t/fig11 \
    experiments/results/study_h100/sweeps/fig11_odometry --json $OUT/compare_fig11.json
step bench_scale 110 python3 -m bugjax bench sweep --config experiments/scale.toml --sample 65536 \
  --chunk-size 65536 --no-mujoco --no-compile-cache --json $OUT/bench_scale_gpu.json
step reproduce_cold 110 env BUGJAX_CACHE_DIR=/tmp/t/cache_rep python3 -m bugjax reproduce --out /tmp/t/rep_cold --quiet &&
  step reproduce_warm 45 env BUGJAX_CACHE_DIR=/tmp/t/cache_rep python3 -m bugjax reproduce --out /tmp/t/rep_warm --quiet
step physics_floor 170 python experiments/lab/physics_floor.py --time-only --variants unroll5 unroll10 newton2/2 \
  dt0.02 --parts physics --batch 1000 --warm 300 --k 20 --json $OUT/physics_floor_gpu.json
tar czf $OUT/sweeps.tgz -C /tmp/t --exclude 'cache_*' . 2>/dev/null
cp $OUT/final.txt $BACK/; tar czf $BACK/final.tgz -C /tmp final; ls -la $BACK
