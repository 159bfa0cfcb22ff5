#!/usr/bin/env bash
# Device job: run the study sweeps in order until DEADLINE seconds (from start) are near,
# tarring every results folder into $OUT after each. A sweep cut off keeps its finished chunks.
# usage: study.sh DEADLINE NAME:CHUNK [NAME:CHUNK ...]
source tools/device/setup.sh || exit 1
deadline=$1; shift
t0=$(date +%s)
mkdir -p /tmp/res
for item in "$@"; do
  name=${item%%:*}; chunk=${item##*:}
  left=$(( deadline - ($(date +%s) - t0) - 25 ))
  if [ $left -lt 60 ]; then echo "skip $name: ${left}s left"; continue; fi
  echo "== $name chunk $chunk, ${left}s left"
  s=$(date +%s.%N)
  timeout $left python3 -m bugjax sweep $name --out /tmp/res/$name --chunk-size $chunk --quiet 2>&1 | tail -n 15
  echo "== $name rc ${PIPESTATUS[0]} wall $(python3 -c "import time; print(round(time.time()-$s, 1))") s"
  tar czf $OUT/results.tgz -C /tmp/res .  # after every sweep: a call cut off keeps what finished
done
ls -la $OUT
