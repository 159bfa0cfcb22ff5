#!/usr/bin/env bash
# Build .gpubundle/learn.tar.xz: the `learn` extra for the GPU image (cp312): evosax and what
# `import evosax.algorithms, optax; from flax import serialization` loads (flax's checkpointing
# stack, orbax and tensorstore, is never imported by bugjax and stays out). A few MB; carry it
# with .gpubundle beside site.tar.xz (tools/device/bundle.sh). Needs pip, unzip, xz.
set -eu
top=$(git rev-parse --show-toplevel); cd "$top"
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
python3 -m pip download -q --no-deps --only-binary=:all: --python-version 3.12 --implementation cp \
  --platform manylinux_2_28_x86_64 --platform manylinux_2_17_x86_64 --platform manylinux2014_x86_64 -d "$work/whl" \
  evosax==0.3.2 flax==0.12.8 optax==0.2.9 msgpack==1.2.4 rich==15.0.0 markdown-it-py==4.4.0 mdurl==0.1.2 \
  pygments==2.21.0 dotmap==1.3.30
mkdir "$work/site"
for w in "$work"/whl/*.whl; do unzip -q -o "$w" -d "$work/site"; done
find "$work/site" -name "__pycache__" -prune -exec rm -rf {} +
mkdir -p .gpubundle
tar cJf .gpubundle/learn.tar.xz -C "$work/site" .
du -sh .gpubundle/learn.tar.xz
