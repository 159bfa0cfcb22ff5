#!/usr/bin/env bash
# Device job (engine speed): this tree's shipped commands end to end through `bugjax bench targets`
# (fig11 and reproduce, cold and warm, fresh processes), the same fig11 of the tree carried in
# /tmp/old (the code before the change) cold and warm on the same card, their tables compared
# episode by episode, then (with SCALE=1) the scale sweep in the time left (scale.sh), else fig11
# warm without XLA's command buffers and the compile profile of fig11's program; each step only if
# its time is left (without /tmp/old, the old code's steps are skipped). Summary in $OUT/speed.txt.
# usage (repo root of the new tree): [TARGETS=fig11,reproduce] [LATER=...] [SCALE=1] speed.sh DEADLINE_S
# (TARGETS: the commands measured first; LATER: those measured after the old code's fig11)
t0=$(date +%s); total=$1
left() { echo $(( total - ($(date +%s) - t0) )); }
source tools/device/setup.sh || exit 1
shim=$PWD/tools/device/shim
mkdir -p /tmp/s
timed() {  # timed NAME NEED DIR CMD...: CMD run in tree DIR if NEED s are left; log in /tmp/s/NAME.log
  local name=$1 need=$2 dir=$3; shift 3
  [ $(left) -lt $need ] && { echo "$name skipped: $(left) s left" | tee -a $OUT/speed.txt; return 1; }
  local s=$(date +%s.%N)
  (cd $dir && PYTHONPATH=/tmp/site:$shim:$dir timeout $(( $(left) - 10 )) "$@") > /tmp/s/$name.log 2>&1; local rc=$?
  echo "$name rc $rc wall $(python3 -c "import time; print(round(time.time() - $s, 1))") s" | tee -a $OUT/speed.txt
  tr '\r' '\n' < /tmp/s/$name.log | grep -v '^\s*$' | grep -v 'ep/s\]$' | tail -n 14 | tee -a $OUT/speed.txt
  return $rc
}
new=$PWD
timed targets_new 150 $new python3 -m bugjax bench targets --commands ${TARGETS:-fig11,reproduce} --work /tmp/s/tn --json $OUT/targets_new.json
# the old code (when /tmp/old is carried) runs fig11's first 6 of its 18 chunks (6,000 episodes; a
# chunk per launch): its compile and per-chunk rate, and the episodes it shares with the new run compared
if [ -d /tmp/old ]; then
  (cd /tmp/old && ln -sfn ../experiments bugjax/experiments && ln -sfn ../models bugjax/models)
  timed fig11_old_cold 120 /tmp/old env BUGJAX_CACHE_DIR=/tmp/s/cache_old python3 -m bugjax sweep fig11_odometry --out /tmp/s/old_cold --max-chunks 6
  timed fig11_old_warm 100 /tmp/old env BUGJAX_CACHE_DIR=/tmp/s/cache_old python3 -m bugjax sweep fig11_odometry --out /tmp/s/old_warm --max-chunks 6
  timed compare 20 $new python3 experiments/lab/compare_sweeps.py /tmp/s/tn/fig11-cold /tmp/s/old_cold --json $OUT/compare_old_new.json
fi
[ -n "$LATER" ] && timed targets_later 150 $new python3 -m bugjax bench targets --commands $LATER --work /tmp/s/tn --json $OUT/targets_later.json
cp /tmp/s/*.log $OUT/ 2>/dev/null
# the cold runs' folders (the studies' tables and report), without the caches
tar czf $OUT/sweeps.tgz -C /tmp/s/tn --exclude 'cache-*' fig11-cold reproduce-cold 2>/dev/null
[ -n "$SCALE" ] && [ $(left) -gt 120 ] && bash tools/device/scale.sh $(left)
timed fig11_nocmdbuf 40 $new env BUGJAX_CACHE_DIR=/tmp/s/tn/cache-fig11 XLA_FLAGS=--xla_gpu_enable_command_buffer= python3 -m bugjax sweep fig11_odometry --out /tmp/s/nocmd --quiet
timed profile 150 $new python3 experiments/lab/compile_profile.py fig11_odometry --batch 6000 --variants all one-alg --json $OUT/compile_profile.json
cp /tmp/s/*.log $OUT/ 2>/dev/null; ls $OUT
