#!/usr/bin/env bash
# On a GPU machine: builds the CUDA backend, runs the whole test suite and the benchmarks, and
# writes the logs and JSON lines to the folder given (default ./gpu-results):
#   bash scripts/gpu-verify.sh "$OUT" [all|tests|benchmarks|sweeps]
# (on the offline GPU machine first `source .devdeps/env.sh`, see ../shared/device/README.md).
# The stages let scarce GPU time be split over calls to one warm machine: the build folder
# ($STOKESIAN_GPU_BUILD, default build-gpu) is reused when it is already there, and
# $STOKESIAN_GPU_TARGETS (below) builds only what a stage runs. $STOKESIAN_SE_MEMORY_GB (e.g. 79 on
# a 141 GB card) runs the large-N SE rows as on a card with that much free memory.
#   tests:      configure, build, ctest
#   benchmarks: the rows the open issues need: benchmark_se_fts 1e3-1e6 (#5), benchmark_seasd
#               from 1e4 (#7)
#   sweeps:     the full tables (SE from 1e3 with errors, SEASD, PSE at φ = 0.1, 0.4, 0.01, DP-FCM),
#               lubrication, BD, pair forces, the microroller example at 2^20 particles (#4), the
#               PSE tolerance and splitting sweeps and a SEASD shear run (#7)
set -uo pipefail
out=${1:-gpu-results}
stage=${2:-all}
mkdir -p "$out"
out=$(cd "$out" && pwd)
cd "$(dirname "$0")/.."
build=${STOKESIAN_GPU_BUILD:-build-gpu}
nvidia-smi -L
cmake -S . -B "$build" -G Ninja -DSTOKESIAN_BACKEND=cuda -DCMAKE_CUDA_ARCHITECTURES=90 \
      -DCMAKE_BUILD_TYPE=Release > "$out/cmake.log" 2>&1 || { tail -20 "$out/cmake.log"; exit 1; }
build=$(cd "$build" && pwd)
# STOKESIAN_GPU_TARGETS (e.g. "benchmark_dpstokes benchmark_se_fts") limits the build to those
# targets, so that a cold machine reaches the benchmarks sooner; the default builds everything.
cmake --build "$build" --parallel ${STOKESIAN_GPU_TARGETS:+--target $STOKESIAN_GPU_TARGETS} > "$out/build.log" 2>&1 ||
  { grep -B2 -A8 error "$out/build.log" | head -60; exit 1; }
if [ "$stage" = all ] || [ "$stage" = tests ]; then
  ctest --test-dir "$build" --output-on-failure --parallel 12 --timeout 400 > "$out/ctest.log" 2>&1
  grep -E "tests passed|tests failed|Failed|\*\*\*" "$out/ctest.log" | tail -30
fi
# Every JSON line goes to one file per stage (the device tool returns at most 8 files). Each
# benchmark has a time cap, so that one slow case cannot eat the whole device session.
if [ "$stage" = all ] || [ "$stage" = benchmarks ]; then
  # Caps sum to ~820 s (two device calls); ordered by what the open issues lack: #5 the SE table
  # from 1e3 (errors to 1e4) to 1e6, the large N one call per tolerance so that the 1e-4 rows at 1e6
  # get their own cap, the r_c trade at 1e5 and the portable transfers for comparison; #7 SEASD and SEASD-nf to 3000
  # with either transfers and from 1e4 (a few steps each), so a call cut short still brings the
  # first ones back. The other benchmarks (DP-FCM, PSE, lubrication, BD, pair forces) are the sweeps stage's.
  se=$build/examples/benchmark_se_fts
  if [ -x "$se" ]; then
    timeout 90 "$se" --max-n 30000 --reps 3 --max-reference-n 10000 --log-level warning 2>>"$out/benchmarks.err" |
      tee -a "$out/benchmarks.json"
    for tolerance in 1e-3 1e-4; do
      timeout 150 "$se" --min-n 100000 --max-n 1000000 --tolerance "$tolerance" --reps 2 --max-reference-n 0 \
        ${STOKESIAN_SE_MEMORY_GB:+--memory-gb $STOKESIAN_SE_MEMORY_GB} --log-level warning 2>>"$out/benchmarks.err" |
        tee -a "$out/benchmarks.json"
    done
  fi
  # the cost model's trade between real and wave space: r_c scaled from the automatic choice
  [ -x "$se" ] && timeout 40 "$se" --min-n 100000 --max-n 100000 --phi 0.45 --tolerance 1e-3 --r-cut-scale 0.8,1.25,1.6 \
    --reps 2 --max-reference-n 0 --log-level warning 2>>"$out/benchmarks.err" | tee -a "$out/benchmarks.json"
  # the warp-per-particle transfers against the portable ones (SpectralEwaldFTS::Parameters::warpTransfers)
  [ -x "$se" ] && timeout 60 "$se" --max-n 100000 --phi 0.45 --tolerance 1e-3 --reps 3 --max-reference-n 0 \
    --transfers portable --log-level warning 2>>"$out/benchmarks.err" | tee -a "$out/benchmarks.json"
  seasd=$build/examples/benchmark_seasd
  if [ -x "$seasd" ]; then
    for transfers in warp portable; do
      timeout 90 "$seasd" --max-n 3000 --steps 5 --max-seconds 20 --transfers "$transfers" --log-level warning \
        2>>"$out/benchmarks.err" | tee -a "$out/benchmarks.json"
    done
    timeout 150 "$seasd" --min-n 10000 --steps 5 --max-seconds 60 --log-level warning 2>>"$out/benchmarks.err" |
      tee -a "$out/benchmarks.json"
  fi
fi
pse=$build/examples/benchmark_pse
if { [ "$stage" = all ] || [ "$stage" = sweeps ]; } && [ -x "$pse" ]; then
  # The full tables and the other benchmarks first (SE from 1e3, SEASD, PSE at the three φ with
  # errors, DP-FCM bottom wall, lubrication, BD, pair forces), then the microrollers at 2^20 (#4),
  # the PSE tolerance and splitting sweeps and a SEASD shear run.
  timeout 150 "$build/examples/benchmark_se_fts" --max-n 30000 --reps 3 --max-reference-n 10000 --log-level warning \
    2>/dev/null | tee -a "$out/sweeps.json"
  for inner in default jacobi; do  # #7: the default (multicolour IC0) inner solve against block-Jacobi
    timeout 100 "$build/examples/benchmark_seasd" --steps 10 --max-seconds 30 --inner "$inner" --log-level warning \
      2>/dev/null | tee -a "$out/sweeps.json"
  done
  timeout 60 "$pse" --phi 0.1 --min-n 1000000 --max-n 4000000 --max-reference-n 0 2>/dev/null | tee -a "$out/sweeps.json"
  for b in benchmark_pse:90 benchmark_lubrication:40 benchmark_bd:20 benchmark_pair_forces:10; do
    timeout "${b##*:}" "$build/examples/${b%%:*}" 2>/dev/null | tee -a "$out/sweeps.json"
  done
  for phi in 0.4 0.01; do timeout 100 "$pse" --phi "$phi" 2>/dev/null | tee -a "$out/sweeps.json"; done
  for args in "--geometry bottom_wall --kernel forces:50" "--geometry bottom_wall --kernel forces_torques --min-n 400000:50" \
              "--geometry slit --min-n 100000:60"; do
    timeout "${args##*:}" "$build/examples/benchmark_dpstokes" ${args%:*} 2>/dev/null | tee -a "$out/sweeps.json"
  done
  # The microroller example at 2^20 particles, a few steps (issue #4: "at up to 10^6 particles").
  (mkdir -p /tmp/rollers && cd /tmp/rollers && timeout 150 "$build/examples/microrollers" --particles 1048576 \
     --steps 20 --output-every 10 --log-level warning 2>&1 | tail -3; cat microrollers_velocity.dat) | tee "$out/microrollers.txt"
  timeout 120 "$pse" --tolerance 1e-4 --max-n 1000000 2>/dev/null | tee -a "$out/sweeps.json"
  for xi in 0.3 0.4 0.5; do
    timeout 60 "$pse" --xi "$xi" --min-n 2000000 --max-n 2000000 --max-reference-n 0 2>/dev/null | tee -a "$out/sweeps.json"
  done
  # SEASD under shear (issue #7): N = 200, φ = 0.45, λ = 2, y₂ = 0.5 at Pe = 10, 2000 steps (2 strain units).
  [ -x "$build/examples/seasd_shear" ] && (mkdir -p /tmp/shear && cd /tmp/shear && timeout 150 "$build/examples/seasd_shear" \
     --particles 200 --peclet 10 --steps 2000 --output-every 20 --log-level warning 2>/dev/null | tail -1) | tee -a "$out/sweeps.json"
fi
