#!/usr/bin/env bash
# On a GPU machine: builds the CUDA backend, runs the whole test suite and the benchmarks, and
# writes the logs and JSON lines to the folder given (default ./gpu-results). One call does it
# all, so that scarce GPU time is spent in a single session:
#   bash scripts/gpu-verify.sh "$OUT"
# (on the offline GPU machine first `source .devdeps/env.sh`, see ../shared/device/README.md).
set -uo pipefail
out=${1:-gpu-results}
mkdir -p "$out"
cd "$(dirname "$0")/.."
nvidia-smi -L | tee "$out/gpu.txt"
cmake -S . -B build-gpu -G Ninja -DSTOKESIAN_BACKEND=cuda -DCMAKE_CUDA_ARCHITECTURES=90 \
      -DCMAKE_BUILD_TYPE=Release > "$out/cmake.log" 2>&1 || { tail -20 "$out/cmake.log"; exit 1; }
cmake --build build-gpu --parallel > "$out/build.log" 2>&1 || { grep -B2 -A8 error "$out/build.log" | head -60; exit 1; }
ctest --test-dir build-gpu --output-on-failure --parallel 4 --timeout 120 > "$out/ctest.log" 2>&1
grep -E "tests passed|tests failed|Failed|\*\*\*" "$out/ctest.log" | tail -30
# Each benchmark gets at most 150 s, so that one slow case cannot eat the whole device session.
for b in benchmark_bd benchmark_pair_forces benchmark_pse benchmark_lubrication benchmark_dpstokes; do
  [ -x "build-gpu/examples/$b" ] && timeout 150 "build-gpu/examples/$b" 2>/dev/null | tee "$out/$b.json"
done
# The PSE table of issue #3: volume fractions 0.01 and 0.4 beside the default 0.1, the tighter
# tolerance, and the splitting sweep at N = 2e6 that calibrates the real/wave cost constants.
pse=build-gpu/examples/benchmark_pse
if [ -x "$pse" ]; then
  for phi in 0.01 0.4; do timeout 100 "$pse" --phi "$phi" 2>/dev/null | tee -a "$out/benchmark_pse_phi.json"; done
  timeout 120 "$pse" --tolerance 1e-4 --max-n 1000000 2>/dev/null | tee "$out/benchmark_pse_tol1e-4.json"
  for xi in 0.3 0.4 0.5; do
    timeout 60 "$pse" --xi "$xi" --min-n 2000000 --max-n 2000000 --max-reference-n 0 2>/dev/null | tee -a "$out/benchmark_pse_xi.json"
  done
fi
