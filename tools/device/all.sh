#!/usr/bin/env bash
# One device call: the three study sweeps (timed, tarred to $OUT), then the issue-6 benchmarks
# in the time left. usage: all.sh STUDY_DEADLINE TOTAL_DEADLINE
t0=$(date +%s)
bash tools/device/study.sh $1 fig11_odometry:6000 fig13_recognition:2200 fig14_distance:2800
left=$(( $2 - ($(date +%s) - t0) ))
echo "== bench: ${left}s left"
source tools/device/setup.sh >/dev/null 2>&1
[ $left -gt 90 ] && timeout $(( left - 20 )) python3 -m bugjax bench sweep --chunk-size 6000 --processes 16 --cpu-sample 32 --mjx-cpu --json $OUT/sweep_gpu.json 2>&1 | tee $OUT/sweep_gpu.txt
left=$(( $2 - ($(date +%s) - t0) ))
[ $left -gt 80 ] && timeout $(( left - 10 )) python3 -m bugjax bench parts --batch 6000 --ticks 20 --json $OUT/parts_gpu.json 2>&1 | tee $OUT/parts_gpu.txt
ls -la $OUT
