#!/usr/bin/env bash
# Source on the device machine (repo root): unpack the carried bundle (tools/device/bundle.sh),
# make package data importable from the source tree, print the machine and versions.
export PYTHONUNBUFFERED=1
[ -d /tmp/site/mujoco ] || { mkdir -p /tmp/site && tar xJf .gpubundle/site.tar.xz -C /tmp/site; } || return 1
for w in .gpubundle/*.whl; do [ -f "$w" ] && python3 -m zipfile -e "$w" /tmp/site; done  # wheels carried beside the bundle (no unzip there)
# etils wants importlib_resources, absent there: the shim maps it to the standard library's.
export PYTHONPATH=/tmp/site:$PWD/tools/device/shim:$PWD
ln -sfn ../experiments bugjax/experiments; ln -sfn ../models bugjax/models
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader
nproc
python3 -c "import jax, mujoco, pyarrow, skimage, scipy, numpy; print('jax', jax.__version__, jax.devices(), 'mujoco', mujoco.__version__, 'pyarrow', pyarrow.__version__, 'numpy', numpy.__version__)"
