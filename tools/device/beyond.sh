#!/usr/bin/env bash
# Device job: the cost of the full-zoo program against the six-algorithm program of the code
# before the zoo (`bench parts`, same card, one after the other; the old code is carried as
# baseline_e882f17/, see README), then the studies beyond the paper in the time left.
# usage: beyond.sh TOTAL_DEADLINE NAME:CHUNK ...
t0=$(date +%s)
total=$1; shift
source tools/device/setup.sh >/dev/null 2>&1 || exit 1
root=$PWD
if [ -d baseline_e882f17 ]; then
  (cd baseline_e882f17 && ln -sfn ../experiments bugjax/experiments && ln -sfn ../models bugjax/models &&
   PYTHONPATH=/tmp/site:$root/tools/device/shim:$PWD timeout 150 python3 -m bugjax bench parts --batch 6000 \
     --ticks 20 --warm 100 --parts tick,physics --json $OUT/parts_six_e882f17_gpu.json 2>&1 | grep -v warp | tee $OUT/parts_six_e882f17_gpu.txt)
fi
timeout 150 python3 -m bugjax bench parts --config zoo_odometry --batch 6000 --ticks 20 --warm 100 --parts tick,physics \
  --json $OUT/parts_zoo_gpu.json 2>&1 | grep -v warp | tee $OUT/parts_zoo_gpu.txt
left=$(( total - ($(date +%s) - t0) ))
bash tools/device/study.sh $left "$@"
