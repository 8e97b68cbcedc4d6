#!/usr/bin/env bash
# Builds the libFuzzer harnesses in BUILD_DIR (configured with clang and GIM_FUZZ=ON if it is
# not yet) and runs each for GIM_FUZZ_SECONDS seconds (default 60) under ASan + UBSan with
# -rss_limit_mb=2048 -malloc_limit_mb=2048 -timeout=10. Fails (exit 1) when any harness crashes,
# leaks, hangs, runs out of memory or reports undefined behaviour; prints one line per harness.
#
#   tests/fuzz/run.sh BUILD_DIR [HARNESS ...]      (harnesses: obj off ply gltf glb gimexr edges)
#
# Environment: GIM_FUZZ_SECONDS (per harness, default 60), GIM_FUZZ_JOBS (build jobs, default 2),
# GIM_FUZZ_MAX_LEN (largest generated input in bytes, default 16384), GIM_FUZZ_ARGS (more
# libFuzzer flags, e.g. "-jobs=4 -workers=4" or "-only_ascii=1").
# The corpus grows across runs in BUILD_DIR/fuzz/corpus/<harness>; a finding is written to
# BUILD_DIR/fuzz/artifacts/<harness>/ (reproduce: BUILD_DIR/tests/fuzz/fuzz_<harness> FILE);
# the full log of each run is BUILD_DIR/fuzz/<harness>.log. Inputs under
# tests/fuzz/regressions/<harness>/ are run once first, then fuzzed from.
set -u
if [ $# -lt 1 ]; then
  sed -n '2,16p' "$0" | sed 's/^# \{0,1\}//'
  exit 2
fi
root=$(cd "$(dirname "$0")/../.." && pwd)
build=$1
shift
harnesses=("$@")
[ ${#harnesses[@]} -eq 0 ] && harnesses=(obj off ply gltf glb gimexr edges)
seconds=${GIM_FUZZ_SECONDS:-60}
jobs=${GIM_FUZZ_JOBS:-2}
maxlen=${GIM_FUZZ_MAX_LEN:-16384}

if [ ! -f "$build/CMakeCache.txt" ]; then
  cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER="${CXX:-clang++}" -DGIM_FUZZ=ON \
    -DGIM_BUILD_TESTS=OFF -DGIM_BUILD_VULKAN=OFF >"$build.configure.log" 2>&1 ||
    { cat "$build.configure.log"; echo "fuzz: configure failed"; exit 1; }
fi
targets=(fuzz_seeds)
for h in "${harnesses[@]}"; do targets+=("fuzz_$h"); done
cmake --build "$build" -j"$jobs" --target "${targets[@]}" >"$build/fuzz-build.log" 2>&1 ||
  { tail -40 "$build/fuzz-build.log"; echo "fuzz: build failed"; exit 1; }

work=$build/fuzz
seeds=$work/seeds
rm -rf "$seeds"
mkdir -p "$seeds"
"$build/tests/fuzz/fuzz_seeds" "$seeds" || { echo "fuzz: fuzz_seeds failed"; exit 1; }
cp "$root"/scenes/*.obj "$seeds/obj/"

# ASan: report leaks, fail on allocation-size overflows rather than returning null.
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:allocator_may_return_null=0:abort_on_error=0}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
# libFuzzer ends a process with _Exit, so the harnesses' atexit handler never removes their
# temporary folders (fuzz_common.h): each run left two in /tmp. They go in a folder of the build
# instead (temp_directory_path() follows TMPDIR), removed after each harness.
scratch=$(cd "$work" && pwd)/tmp
failed=0
for h in "${harnesses[@]}"; do
  rm -rf "$scratch"
  mkdir -p "$scratch"
  bin=$build/tests/fuzz/fuzz_$h
  export TMPDIR=$scratch
  corpus=$work/corpus/$h
  artifacts=$work/artifacts/$h
  regressions=$root/tests/fuzz/regressions/$h
  log=$work/$h.log
  mkdir -p "$corpus" "$artifacts"
  : >"$log"
  flags=(-rss_limit_mb=2048 -malloc_limit_mb=2048 -timeout=10 -max_len="$maxlen" -print_final_stats=1
         -artifact_prefix="$artifacts/")
  status=ok
  # The regression inputs once each (a directory argument with -runs=0 runs every file in it).
  if [ -d "$regressions" ] && [ -n "$(ls -A "$regressions")" ]; then
    "$bin" "${flags[@]}" -runs=0 "$regressions" >>"$log" 2>&1 || status="FAILED on a regression input"
  fi
  if [ "$status" = ok ]; then
    dirs=("$corpus" "$seeds/$h")
    [ -d "$regressions" ] && dirs+=("$regressions")
    # shellcheck disable=SC2086
    "$bin" "${flags[@]}" -max_total_time="$seconds" ${GIM_FUZZ_ARGS:-} "${dirs[@]}" >>"$log" 2>&1 || status=FAILED
  fi
  runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | tail -1 | grep -o '[0-9]*$')
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | grep -o '[0-9]*$')
  files=$(find "$corpus" -type f | wc -l)
  if [ "$status" = ok ]; then
    echo "fuzz_$h: ok: ${runs:-0} runs in ${seconds} s, coverage ${cov:-?} edges, corpus $files files"
  else
    failed=1
    what=$(grep -m1 -oE 'ERROR: [A-Za-z]+Sanitizer: [a-z-]+|runtime error: .*|ERROR: libFuzzer: [a-z-]+|==[0-9]+== ERROR: libFuzzer: [a-z-]+' "$log" | head -1)
    artifact=$(grep -oE "Test unit written to [^ ]+" "$log" | tail -1 | sed 's/Test unit written to //')
    echo "fuzz_$h: $status: ${what:-see log} ${artifact:+(input: $artifact)} (log: $log)"
  fi
  rm -rf "$scratch"
done
exit $failed
