#!/usr/bin/env bash
# On a GPU machine: the GPU time of every kernel of one program run, summed per kernel name, by
# Nsight Compute (ncu, which serialises the kernels; its wall times are not the benchmark's):
#   bash scripts/gpu-profile.sh OUT NAME TARGET [ARGS...]
# builds the CMake target TARGET in $STOKESIAN_GPU_BUILD (default build-gpu; configured as
# gpu-verify.sh does), runs build/examples/TARGET ARGS under ncu and writes OUT/NAME.csv (ncu's
# per-kernel summary of gpu__time_duration.sum) and OUT/NAME.txt (the program's own output).
set -uo pipefail
out=$1 name=$2 target=$3
shift 3
mkdir -p "$out"
out=$(cd "$out" && pwd)
cd "$(dirname "$0")/.."
build=${STOKESIAN_GPU_BUILD:-build-gpu}
[ -f "$build/build.ninja" ] || cmake -S . -B "$build" -G Ninja -DSTOKESIAN_BACKEND=cuda -DCMAKE_CUDA_ARCHITECTURES=90 \
  -DCMAKE_BUILD_TYPE=Release > "$out/cmake.log" 2>&1 || { tail -20 "$out/cmake.log"; exit 1; }
cmake --build "$build" --target "$target" > "$out/build-$name.log" 2>&1 || { grep -B2 -A8 error "$out/build-$name.log" | head -40; exit 1; }
ncu=$(command -v ncu || ls /opt/nvidia/nsight-compute/*/ncu 2>/dev/null | head -1)
"$ncu" --metrics gpu__time_duration.sum --cache-control none --clock-control none --print-summary per-kernel --csv \
  "$build/examples/$target" "$@" > "$out/$name.csv" 2> "$out/$name.txt"
echo "$name: rc $?, $(wc -l < "$out/$name.csv") lines"
