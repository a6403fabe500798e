#!/usr/bin/env bash
# The reliability job (CI runs it after the test suite, whose shader cache it reuses; about 30
# minutes on 2 cores):
#   1. the whole test suite built with AddressSanitizer + UndefinedBehaviorSanitizer
#      (build-asan/), on lavapipe with the validation layer, as ctest runs it;
#   2. every libFuzzer target (build-fuzz/, clang) for $NVS_FUZZ_SECONDS (default 60) seconds
#      from its committed corpus, new inputs kept in build-fuzz/corpus/ (the committed corpus
#      is not touched; an input that crashes is left in build-fuzz/artifacts/ and fails the job);
#   3. the figures the README's reliability section quotes, in build-asan/reliability.json,
#      printed at the end.
# Installs what it needs beyond scripts/setup.sh (clang and its sanitizer runtimes).
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/packages.sh
ensure_packages clang libclang-rt-14-dev
jobs=${NVS_JOBS:-2}
seconds=${NVS_FUZZ_SECONDS:-60}

# Mesa, the Vulkan loader and the validation layer keep some allocations until exit by design
# (not our code, not rebuilt with ASan); tests/sanitizer/lsan.supp names them. Any report of
# our code aborts the test that met it.
export ASAN_OPTIONS="abort_on_error=1:detect_leaks=1:strict_string_checks=1:check_initialization_order=1"
export LSAN_OPTIONS="suppressions=$PWD/tests/sanitizer/lsan.supp:print_suppressions=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"

t0=$SECONDS
# The plain build's test cache (filled by the suite CI ran first) serves this suite's shaders too:
# tests/CMakeLists.txt says why.
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS_RELEASE=-O1 -DNVS_SANITIZE=ON -DNVS_BUILD_BENCH=OFF \
  -DNVS_TEST_CACHE="$PWD/build/test-cache" >/dev/null
cmake --build build-asan -j "$jobs"
rm -rf build-asan/figures
ctest --test-dir build-asan --output-on-failure -j "$jobs" | tee build-asan/ctest.log
asan_tests=$(grep -o '[0-9]* tests passed, 0 tests failed out of [0-9]*' build-asan/ctest.log | grep -o '[0-9]*$')
asan_minutes=$(((SECONDS - t0 + 59) / 60))

CC=clang CXX=clang++ cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS_RELEASE=-O1 -DNVS_FUZZ=ON \
  -DNVS_BUILD_TESTS=OFF -DNVS_BUILD_BENCH=OFF >/dev/null
cmake --build build-fuzz -j "$jobs" --target fuzz_all
mkdir -p build-fuzz/artifacts
# fuzz_one T: target T for $seconds from its committed corpus; its output in build-fuzz/T.log,
# its exit status in build-fuzz/T.rc. libFuzzer runs on one core, so $jobs targets run at once.
fuzz_one() {
  local t=$1 rc=0
  mkdir -p "build-fuzz/corpus/$t"
  build-fuzz/fuzz/fuzz_$t "build-fuzz/corpus/$t" "tests/fuzz/corpus/$t" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
    -artifact_prefix="build-fuzz/artifacts/$t-" -print_final_stats=1 >"build-fuzz/$t.log" 2>&1 || rc=$?
  echo $rc >"build-fuzz/$t.rc"
}
targets=$(ls tests/fuzz/corpus)
for t in $targets; do
  while [ "$(jobs -rp | wc -l)" -ge "$jobs" ]; do wait -n || true; done
  fuzz_one "$t" &
done
wait
fuzz_json="{"
for t in $targets; do
  [ "$(cat "build-fuzz/$t.rc")" = 0 ] ||
    { tail -40 "build-fuzz/$t.log"; echo "reliability: fuzz target $t found a crash or a hang: build-fuzz/artifacts/$t-*"; exit 1; }
  runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "build-fuzz/$t.log" | grep -o '[0-9]*$')
  echo "fuzz $t: $runs inputs in ${seconds} s, no crash"
  fuzz_json+="\"$t\": $runs, "
done
fuzz_json="${fuzz_json%, }}"

found=$(ls tests/fuzz/corpus/*/crash-* 2>/dev/null | wc -l)
kills=$(cat build-asan/figures/kills.json)
cat >build-asan/reliability.json <<JSON
{"sanitizer_suite": {"tests_passed": $asan_tests, "minutes": $asan_minutes}, "fuzz_seconds_per_target": $seconds,
 "fuzz_executions": $fuzz_json, "crashes_found_and_fixed": $found, "kills_survived": $kills}
JSON
cat build-asan/reliability.json
echo "reliability: $(((SECONDS + 59) / 60)) minutes in all (sanitizer build and suite $asan_minutes)"
