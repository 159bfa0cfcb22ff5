#!/usr/bin/env bash
# Device job: the four study sweeps (tarred to $OUT/results.tgz), then the controller variants of
# experiments/results/study_code_diff/configs in one process (tarred to $OUT/variants.tgz).
# usage: studies.sh STUDY_DEADLINE TOTAL_DEADLINE
t0=$(date +%s)
bash tools/device/study.sh $1 fig11_odometry:6000 fig13_recognition:2200 fig14_distance:2800 fig13_fp_paper:1200
source tools/device/setup.sh >/dev/null 2>&1
left=$(( $2 - ($(date +%s) - t0) ))
echo "== variants: ${left}s left"
python3 tools/device/variants.py $(( left - 20 )) /tmp/var experiments/results/study_code_diff/configs/*.toml 2>&1 | grep -v Warning
tar czf $OUT/variants.tgz -C /tmp/var . && ls -la $OUT
