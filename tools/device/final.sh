#!/usr/bin/env bash
# Device job, one call: the CPU baseline and the GPU targets on one machine, each step only if
# its time is left. 1) `bench sweep` of fig11: MJX on the GPU beside MuJoCo C in 16 processes, one
# episode at a time and in lockstep batches of 32 (the best CPU path); 2) targets.sh's end-to-end
# targets (fig11 cold and its agreement, reproduce cold and warm); 3) `bench sweep` of the scale
# sweep's first 65,536 episodes as one chunk on the GPU (its rate at the scale batch and the 600k
# run projected from it); 4) the physics floor's GPU timing. Everything goes to /tmp/final, tarred
# to $OUT/final.tgz (a call brings back at most 8 files); the step summary also to $OUT/final.txt.
# usage: final.sh TOTAL_DEADLINE
t0=$(date +%s); total=$1
left() { echo $(( total - ($(date +%s) - t0) )); }
source tools/device/setup.sh || exit 1
BACK=$OUT; export OUT=/tmp/final; mkdir -p $OUT
step() {  # step NAME MIN_SECONDS CMD...: CMD under a timeout of the time left, its log in $OUT/NAME.txt
  local name=$1 need=$2; shift 2
  [ $(left) -lt $need ] && { echo "$name skipped: $(left) s left" | tee -a $OUT/final.txt; return; }
  local s=$(date +%s)
  timeout $(( $(left) - 10 )) "$@" > $OUT/$name.txt 2>&1
  echo "$name rc $? in $(( $(date +%s) - s )) s" | tee -a $OUT/final.txt
  tr '\r' '\n' < $OUT/$name.txt | grep -v '^\s*$' | tail -n 14
}
step bench_fig11 200 python3 -m bugjax bench sweep --config fig11_odometry --processes 16 --cpu-sample 256 \
  --mujoco-batch 1,32 --json $OUT/bench_fig11_gpu.json
step targets_run 240 bash tools/device/targets.sh $(( $(left) - 130 )) 0
step bench_scale 110 python3 -m bugjax bench sweep --config experiments/scale.toml --sample 65536 \
  --chunk-size 65536 --no-mujoco --json $OUT/bench_scale_gpu.json
step physics_floor 170 python3 -m experiments.physics_floor --time-only --variants unroll5 unroll10 newton2/2 \
  dt0.02 --parts physics --batch 1000 --warm 300 --k 20 --json $OUT/physics_floor_gpu.json
cp $OUT/final.txt $BACK/; tar czf $BACK/final.tgz -C /tmp final; ls -la $BACK
