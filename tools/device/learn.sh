#!/usr/bin/env bash
# Device job for the learned navigator (docs/tutorials/learned.md), on one GPU, carrying .gpubundle
# (site.tar.xz from bundle.sh, learn.tar.xz from learn_bundle.sh). The run folder lives in out/
# (git-ignored, kept between calls on a warm machine); every call tars it back to $OUT.
#   bash tools/device/learn.sh train BUDGET   train experiments/train_navigator.toml for at most
#                                             BUDGET s of this call (resuming the folder's run);
#                                             call again until train.json says done, or until
#                                             900 s of training wall time (the 15 min)
#   bash tools/device/learn.sh study BUDGET   the study learned_vs_bugs with the trained policy,
#                                             then its report and experiments/lab/learned_summary.py
#                                             (table, targets, failures to replay), to $OUT/study.tgz;
#                                             a study of an earlier checkpoint there is replaced
source tools/device/setup.sh || exit 1
[ -d /tmp/site/evosax ] || tar xJf .gpubundle/learn.tar.xz -C /tmp/site || exit 1
mode=$1; budget=$2
run=out/train/navigator
mkdir -p out
if [ "$mode" = train ]; then
  spent=$(python3 -c "import json,sys; print(json.load(open('$run/train.json'))['wall_s'])" 2>/dev/null || echo 0)
  left=$(python3 -c "print(int(min($budget - 60, 900 - $spent)))")  # 60 s: compile, arenas, tar
  echo "== train: ${spent}s spent before, ${left}s budget now"
  if [ "$left" -gt 30 ]; then
    resume=""; [ -f $run/strategy.msgpack ] && resume=--resume
    s=$(date +%s)
    python3 -m bugjax train experiments/train_navigator.toml --out $run $resume --time-budget $left --quiet
    echo "== train rc $? wall $(( $(date +%s) - s )) s"
  fi
  tail -n 3 $run/log.csv
  cat $run/train.json | python3 -c "import json,sys; d=json.load(sys.stdin); print({k: d[k] for k in ('generations','episodes','wall_s','device','done')})"
  tar czf $OUT/train.tgz -C out/train navigator
elif [ "$mode" = study ]; then
  s=$(date +%s)
  timeout $(( budget - 90 )) python3 -m bugjax sweep learned_vs_bugs --set policy.checkpoint=$run/policy.npz \
    --out out/learned_vs_bugs --force --quiet 2>&1 | tail -n 15
  echo "== sweep rc ${PIPESTATUS[0]} wall $(( $(date +%s) - s )) s"
  timeout 80 python3 -m bugjax report out/learned_vs_bugs --out out/learned_vs_bugs/report --force 2>&1 | tail -n 5
  python3 experiments/lab/learned_summary.py out/learned_vs_bugs --checkpoint $run/policy.npz | tail -n 40
  mkdir -p out/learned_vs_bugs/training && cp $run/log.csv $run/train.json $run/learning_curve.png $run/policy.npz out/learned_vs_bugs/training/
  tar czf $OUT/study.tgz -C out learned_vs_bugs
fi
ls -la $OUT
