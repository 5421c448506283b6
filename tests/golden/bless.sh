#!/usr/bin/env bash
# Re-blesses the golden logs: builds sae-sim and sae-replay (release preset), records again each
# run of runs.txt whose log no longer replays (every run with BLESS_ALL=1), checks the new log
# replays, and replaces <name>.log.tar.xz and <name>.expected. Run it
# only when a change of behaviour is meant, and commit the new files with that change:
#   tests/golden/bless.sh            (from the repository root; BUILD_PRESET=... for another build)
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
preset=${BUILD_PRESET:-release}
cd "$root"
cmake --preset "$preset" > /dev/null
cmake --build --preset "$preset" --target sae-sim sae-replay
bin="$root/build/$preset/bin"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
while IFS='|' read -r name args; do
  [[ "$name" =~ ^[[:space:]]*(#|$) ]] && continue
  name=$(echo "$name" | tr -d '[:space:]')
  # A golden log that still replays to its blessed line is kept (no churn in the repository).
  if [[ -f "$here/$name.log.tar.xz" && -f "$here/$name.expected" && -z "${BLESS_ALL:-}" ]]; then
    (cd "$work" && cmake -E tar xf "$here/$name.log.tar.xz")
    if [[ "$("$bin/sae-replay" "$work/$name.log" --quiet 2> /dev/null)" == "$(cat "$here/$name.expected")" ]]; then
      echo "== $name: still replays, kept (BLESS_ALL=1 records it again anyway)"
      continue
    fi
  fi
  echo "== $name: sae-sim $args"
  # shellcheck disable=SC2086  # the arguments are words
  "$bin/sae-sim" $args --quiet --out "$work/$name" --record "$work/$name.log"
  summary="$work/$name/summary.json"
  hash=$(sed -n 's/.*"output_hash": "\([0-9a-f]*\)".*/\1/p' "$summary")
  ticks=$(sed -n 's/.*"ticks": \([0-9]*\).*/\1/p' "$summary")
  expected="OK $ticks ticks, output_hash $hash"
  got=$("$bin/sae-replay" "$work/$name.log" --quiet)
  if [[ "$got" != "$expected" ]]; then
    echo "bless.sh: $name: the new log does not replay: '$got' (want '$expected')" >&2
    exit 1
  fi
  (cd "$work" && cmake -E tar cJf "$here/$name.log.tar.xz" "$name.log")
  echo "$expected" > "$here/$name.expected"
  echo "   $expected; $(du -h "$here/$name.log.tar.xz" | cut -f1) packed"
done < "$here/runs.txt"
