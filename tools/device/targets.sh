#!/usr/bin/env bash
# Device job: named studies first (study.sh), then issue-15's end-to-end targets in the time left,
# each a fresh process timed from its start: fig11 with an empty compilation cache (cold), its
# episode-by-episode agreement with the committed H100 run, then `bugjax reproduce` cold (empty
# cache) and warm (the cache the cold run filled, a new output folder). Timings: $OUT/targets.txt.
# usage: targets.sh TOTAL_DEADLINE STUDY_DEADLINE [NAME:CHUNK ...]
t0=$(date +%s)
total=$1; studies=$2; shift 2
[ $# -gt 0 ] && bash tools/device/study.sh $studies "$@"
source tools/device/setup.sh >/dev/null 2>&1 || exit 1
left() { echo $(( total - ($(date +%s) - t0) )); }
timed() {  # timed LABEL BUDGET CMD...: wall seconds of CMD (a fresh process) into targets.txt
  local label=$1 budget=$2; shift 2
  [ $budget -lt 30 ] && { echo "$label skipped: ${budget}s left" | tee -a $OUT/targets.txt; return 1; }
  local s=$(date +%s.%N)
  timeout $budget "$@" > $OUT/$label.log 2>&1; local rc=$?
  echo "$label rc $rc wall $(python3 -c "import time; print(round(time.time()-$s, 1))") s" | tee -a $OUT/targets.txt
  tail -n 4 $OUT/$label.log
}
mkdir -p /tmp/t
BUGJAX_CACHE_DIR=/tmp/t/cache_fig11 timed fig11_cold $(( $(left) - 20 )) \
  python3 -m bugjax sweep fig11_odometry --out /tmp/t/fig11 --chunk-size 6000 --quiet &&
  python3 experiments/compare_sweeps.py /tmp/t/fig11 experiments/results/study_h100/sweeps/fig11_odometry \
    --json $OUT/compare_fig11.json 2>&1 | tail -n 12 | tee $OUT/compare_fig11.txt
BUGJAX_CACHE_DIR=/tmp/t/cache_rep timed reproduce_cold $(( $(left) - 20 )) \
  python3 -m bugjax reproduce --out /tmp/t/rep_cold --quiet
BUGJAX_CACHE_DIR=/tmp/t/cache_rep timed reproduce_warm $(( $(left) - 15 )) \
  python3 -m bugjax reproduce --out /tmp/t/rep_warm --quiet
tar czf $OUT/targets.tgz -C /tmp/t --exclude 'cache_*' . 2>/dev/null
ls -la $OUT
