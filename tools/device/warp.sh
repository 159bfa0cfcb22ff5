#!/usr/bin/env bash
# Device job (MJX's Warp implementation against its JAX implementation, same card, same tree):
# the Warp parity tests (tests/test_physics_warp.py), fig11 as shipped with --physics jax (cold) and
# --physics warp (cold, then warm), the two tables compared episode by episode, then the batch
# scaling of both (bench scaling --axis batch), each step only if its time is left.
# Needs warp-lang on the machine: ../shared/tools/warp-parts.sh packs it in two parts, carried by
# two calls before this one (.warp1, .warp2: copied to /tmp/wp), or WARP_SITE pointing at it.
# usage (repo root): warp.sh DEADLINE_S [BATCHES]   summary in $OUT/warp.txt
t0=$(date +%s); total=$1; batches=${2:-16384,65536,131072}
left() { echo $(( total - ($(date +%s) - t0) )); }
source tools/device/setup.sh || exit 1
if [ ! -d /tmp/wsite/warp ]; then
  mkdir -p /tmp/wsite && cat /tmp/wp/part.* | xz -d | tar x -C /tmp/wsite || { echo "no warp parts in /tmp/wp"; exit 1; }
fi
export PYTHONPATH=/tmp/wsite:$PYTHONPATH
python3 -c "import warp; print('warp', warp.__version__)" | tee $OUT/warp.txt
mkdir -p /tmp/w
timed() {  # timed NAME NEED CMD...: CMD if NEED s are left; log in /tmp/w/NAME.log, its tail in warp.txt
  local name=$1 need=$2; shift 2
  [ $(left) -lt $need ] && { echo "$name skipped: $(left) s left" | tee -a $OUT/warp.txt; return 1; }
  local s=$(date +%s.%N)
  timeout $(( $(left) - 10 )) "$@" > /tmp/w/$name.log 2>&1; local rc=$?
  echo "$name rc $rc wall $(python3 -c "import time; print(round(time.time() - $s, 1))") s" | tee -a $OUT/warp.txt
  tr '\r' '\n' < /tmp/w/$name.log | grep -v '^\s*$' | grep -v 'ep/s\]$' | grep -v '^Module ' | tail -n 12 | tee -a $OUT/warp.txt
  return $rc
}
timed tests 120 python3 -m pytest -p no:cacheprovider -o addopts="" -m warp -q tests/test_physics_warp.py
timed fig11_jax_cold 90 env BUGJAX_CACHE_DIR=/tmp/w/cache_jax python3 -m bugjax sweep fig11_odometry --out /tmp/w/jax --quiet
timed fig11_warp_cold 120 env BUGJAX_CACHE_DIR=/tmp/w/cache_warp python3 -m bugjax sweep fig11_odometry --physics warp --out /tmp/w/warp --quiet
timed fig11_warp_warm 60 env BUGJAX_CACHE_DIR=/tmp/w/cache_warp python3 -m bugjax sweep fig11_odometry --physics warp --out /tmp/w/warp2 --quiet
timed compare 20 python3 experiments/lab/compare_sweeps.py /tmp/w/warp /tmp/w/jax --json $OUT/compare_warp_jax.json
timed scaling_warp 90 env BUGJAX_CACHE_DIR=/tmp/w/cache_warp python3 -m bugjax bench scaling --axis batch --physics warp --batch $batches --json $OUT/scaling_warp.json
timed scaling_jax 90 env BUGJAX_CACHE_DIR=/tmp/w/cache_jax python3 -m bugjax bench scaling --axis batch --physics jax --batch $batches --json $OUT/scaling_jax.json
tar czf $OUT/logs.tgz -C /tmp/w $(cd /tmp/w && ls *.log) 2>/dev/null; ls $OUT
