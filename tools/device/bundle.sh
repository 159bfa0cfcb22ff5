#!/usr/bin/env bash
# Build .gpubundle/site.tar.xz: every cp312 package the GPU image lacks (MuJoCo, MJX, scikit-image,
# pyarrow, ...) unpacked, trimmed of what bugjax never imports, xz-compressed to ~43 MB so that it
# fits the device tool's 64 MiB per call with the working tree. Needs pip, unzip, xz; a few minutes.
set -eu
top=$(git rev-parse --show-toplevel); cd "$top"
grep -qxF '/.gpubundle/' .git/info/exclude 2>/dev/null || echo '/.gpubundle/' >> .git/info/exclude
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
python3 -m pip download -q --no-deps --only-binary=:all: --python-version 3.12 --implementation cp \
  --platform manylinux_2_28_x86_64 --platform manylinux_2_27_x86_64 --platform manylinux_2_24_x86_64 \
  --platform manylinux_2_17_x86_64 --platform manylinux2014_x86_64 --platform manylinux1_x86_64 -d "$work/whl" \
  mujoco==3.17.0 mujoco-mjx==3.17.0 etils==1.13.0 absl-py==2.5.1 trimesh==5.2.5 glfw==2.11.1 \
  websockets==17.4 scikit-image==0.26.0 lazy_loader==0.6 imageio==2.38.2 tifffile==2026.3.3 \
  networkx==3.6.1 tqdm==4.70.1 pyarrow==26.0.1 pyyaml==6.0.2 pillow==11.3.0
mkdir "$work/site"
for w in "$work"/whl/*.whl; do unzip -q -o "$w" -d "$work/site"; done
cd "$work/site"
# pyarrow: keep arrow, compute, acero, dataset, substrait, parquet (lib links them); drop flight,
# cloud filesystems, ORC, C++ tests, headers and sources.
rm -rf pyarrow/libarrow_flight.so.* pyarrow/_flight* pyarrow/libarrow_python_flight* pyarrow/_s3fs* \
  pyarrow/libarrow_s3.so.* pyarrow/_gcsfs* pyarrow/_azurefs* pyarrow/_hdfs* pyarrow/_orc* pyarrow/_dataset_orc* \
  pyarrow/_pyarrow_cpp_tests* pyarrow/libarrow_python.so pyarrow/libarrow_python.so.*.*.* \
  pyarrow/libarrow_python_parquet_encryption.so pyarrow/libarrow_python_parquet_encryption.so.*.*.* \
  pyarrow/include pyarrow/tests pyarrow/src
find pyarrow \( -name "*.pyx" -o -name "*.pxd" -o -name "*.pxi" -o -name "*.h" \) -delete
# MuJoCo: no studio, headers or Filament renderer; no OpenGL bindings (headless sweeps only).
rm -rf mujoco/experimental mujoco/include mujoco/_render_filament* OpenGL pillow.libs/libavif* PIL/_avif* \
  skimage/data skimage/*/tests networkx/*/tests
find . -name "__pycache__" -prune -exec rm -rf {} +
cd "$top"; mkdir -p .gpubundle
tar cJf .gpubundle/site.tar.xz -C "$work/site" .
du -sh .gpubundle/site.tar.xz
