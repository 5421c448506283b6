#!/usr/bin/env bash
# A fuzzing campaign: runs each libFuzzer harness for SAE_CAMPAIGN_RUNS executions (default 1e7,
# the issue 18 target) one after the other, and writes a table of executions, coverage (cov: and
# ft: of libFuzzer's final line) and crashes per harness. A crash, leak, timeout or out-of-memory
# input is copied into the harness's regression corpus (fuzz/corpus/<name>/regression-<sha1>),
# which CI replays (.ci/fuzz, and the <name>_replay ctest tests of the gcc builds).
#
#   fuzz/campaign.sh [harness ...]        (default: every fuzz/fuzz_*.cpp)
#
# SAE_CAMPAIGN_RUNS        executions per harness (default 10000000)
# SAE_CAMPAIGN_MAX_SECONDS wall-clock cap per harness, 0 = none (default 0); a capped run reports
#                          the executions it reached
# SAE_FUZZ_BUILD_DIR       the fuzz build (default build/fuzz; configured and built here)
# SAE_CAMPAIGN_DIR         working corpora, logs and the table (default build/fuzz-campaign);
#                          a second campaign continues from the corpora the first one grew
# One process at a time on purpose: the machine is shared.
set -euo pipefail
cd "$(dirname "$0")/.."
# Undefined behaviour stops the run like a crash (by default UBSan reports it and goes on).
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}"
runs="${SAE_CAMPAIGN_RUNS:-10000000}"
max_seconds="${SAE_CAMPAIGN_MAX_SECONDS:-0}"
build="${SAE_FUZZ_BUILD_DIR:-build/fuzz}"
work="${SAE_CAMPAIGN_DIR:-build/fuzz-campaign}"
if [ $# -gt 0 ]; then
  targets=("$@")
else
  targets=()
  for src in fuzz/fuzz_*.cpp; do targets+=("$(basename "$src" .cpp)"); done
fi
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
  -DSAE_BUILD_FUZZERS=ON -DSAE_BUILD_TESTS=OFF -DSAE_BUILD_BENCHMARKS=OFF >/dev/null
cmake --build "$build" --target "${targets[@]}" -j2
mkdir -p "$work"
table="$work/results.md"
{
  echo "| harness | executions | seconds | cov | ft | crashes | regression inputs |"
  echo "|---|---:|---:|---:|---:|---:|---|"
} >"$table"
status=0
for name in "${targets[@]}"; do
  corpus="fuzz/corpus/$name"
  mkdir -p "$work/$name/corpus" "$work/$name/artifacts"
  rm -f "$work/$name/artifacts/"*
  log="$work/$name/fuzz.log"
  echo "== $name: up to $runs executions"
  start=$SECONDS
  set +e
  "$build/bin/$name" "$work/$name/corpus" "$corpus" -runs="$runs" \
    -max_total_time="$max_seconds" -timeout=120 -artifact_prefix="$work/$name/artifacts/" \
    -print_final_stats=1 >"$log" 2>&1
  rc=$?
  set -e
  seconds=$((SECONDS - start))
  executions=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  last=$(grep -E '^#[0-9]+' "$log" | tail -1 || true)
  cov=$(echo "$last" | sed -n 's/.* cov: \([0-9]*\).*/\1/p')
  ft=$(echo "$last" | sed -n 's/.* ft: \([0-9]*\).*/\1/p')
  crashes=0
  copied=""
  for artifact in "$work/$name/artifacts/"*; do
    [ -f "$artifact" ] || continue
    crashes=$((crashes + 1))
    target="$corpus/regression-$(sha1sum "$artifact" | cut -c1-16)"
    cp "$artifact" "$target"
    copied="$copied $(basename "$target") ($(basename "$artifact" | cut -d- -f1))"
  done
  if [ $rc -ne 0 ] && [ $crashes -eq 0 ]; then crashes="exit $rc"; fi
  [ $rc -ne 0 ] && status=1
  echo "| $name | ${executions:-?} | $seconds | ${cov:-?} | ${ft:-?} | $crashes |${copied:- none} |" \
    >>"$table"
  echo "   executions ${executions:-?}, cov ${cov:-?}, ft ${ft:-?}, crashes $crashes, $seconds s"
done
echo "== table: $table"
cat "$table"
exit $status
