#!/usr/bin/env bash
# Device job: the 600,000-episode scale sweep (experiments/scale.toml, as shipped: chunks of 10,000,
# launches sized to the card) into /tmp/scale. It resumes: a second call on the same warm machine
# runs the chunks left. The wall time of each call goes to $OUT/scale.txt with the sweep's summary
# (episodes/s, peak device memory); when every chunk is done, its report is written (timed) and the
# report, the manifest and the logs are tarred to $OUT/scale_report.tgz, and the episode table to
# $OUT/scale_episodes.tar.* in parts of 15 MiB (what comes back from a call: 16 MiB a file).
# usage: scale.sh DEADLINE
t0=$(date +%s); total=$1
source tools/device/setup.sh || exit 1
s=$(date +%s.%N)
# Whole launches only (12 chunks, 118-120 s each on an H100: LAUNCH_S, with FIXED_S for the arenas,
# program and compile before the first) in the time left, so the call ends between launches rather
# than killing one.
left=$(( total - 30 - ($(date +%s) - t0) )); most=$(( (left - ${FIXED_S:-40}) / ${LAUNCH_S:-125} * 12 ))
[ $most -ge 12 ] && limit="--max-chunks $most" || limit=""
timeout $left python3 -m bugjax sweep scale --out /tmp/scale $limit >> $OUT/scale.log 2>&1
rc=$?
echo "scale rc $rc wall $(python3 -c "import time; print(round(time.time()-$s, 1))") s" | tee -a $OUT/scale.txt
tr '\r' '\n' < $OUT/scale.log | grep -v '^\s*$' | tail -n 8 | tee -a $OUT/scale.txt
ls /tmp/scale | tail -n 3
# every chunk done: the report of the 600k (timed; its own line in scale.txt), then the folder
if [ $rc -eq 0 ] && tail -n 4 $OUT/scale.log | grep -q ' 0 left'; then
  r=$(date +%s.%N)
  timeout $(( total - 20 - ($(date +%s) - t0) )) python3 -m bugjax report /tmp/scale --out /tmp/scale_report > $OUT/scale_report.log 2>&1
  echo "scale report rc $? wall $(python3 -c "import time; print(round(time.time()-$r, 1))") s" | tee -a $OUT/scale.txt
  tar czf $OUT/scale_report.tgz -C /tmp scale_report scale/manifest.json
  tar cf - -C /tmp scale/episodes.parquet | split -b 15m - $OUT/scale_episodes.tar.
  ls -la $OUT
fi
