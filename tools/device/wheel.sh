#!/usr/bin/env bash
# Device job: the wheel-odometry study, then `bench parts` of both robots on the same card, in
# the time left. usage: wheel.sh TOTAL_DEADLINE
t0=$(date +%s)
bash tools/device/study.sh $(( $1 - 150 )) experiments/wheel_odometry.toml:21600
source tools/device/setup.sh >/dev/null 2>&1
for robot in planar wheeled; do
  left=$(( $1 - ($(date +%s) - t0) ))
  [ $left -gt 60 ] || { echo "skip bench parts $robot: ${left}s left"; continue; }
  timeout $(( left - 10 )) python3 -m bugjax bench parts --robot $robot --batch 6000 --ticks 20 \
    --parts tick,physics --json $OUT/parts_${robot}_gpu.json 2>&1 | tee $OUT/parts_${robot}_gpu.txt
done
ls -la $OUT
