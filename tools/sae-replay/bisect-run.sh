#!/usr/bin/env bash
# For `git bisect run`: builds sae-replay at the checked-out commit and replays one log.
#   exit 0    the commit replays the log bit for bit (good)
#   exit 1    the replay diverges (bad)
#   exit 125  the commit cannot be tested (it does not build, or cannot read the log)
# Keep the log outside the work tree (bisect checks out other commits):
#   cp tests/golden/... /tmp/run.log   # or a log recorded with sae-sim --record
#   git bisect start BAD GOOD && git bisect run tools/sae-replay/bisect-run.sh /tmp/run.log
# BUILD_PRESET (default release) picks the build.
set -uo pipefail
if [[ $# -ne 1 ]]; then
  echo "usage: $0 LOG" >&2
  exit 125
fi
log=$(realpath "$1")
root=$(git rev-parse --show-toplevel) || exit 125
cd "$root" || exit 125
preset=${BUILD_PRESET:-release}
if ! { cmake --preset "$preset" > /dev/null && cmake --build --preset "$preset" --target sae-replay > /dev/null; }; then
  echo "bisect-run: $(git rev-parse --short HEAD): sae-replay does not build: skipped" >&2
  exit 125
fi
"build/$preset/bin/sae-replay" "$log" --quiet
status=$?
case $status in
  0) exit 0 ;;
  1) exit 1 ;;
  *) echo "bisect-run: $(git rev-parse --short HEAD): cannot replay the log (exit $status): skipped" >&2
     exit 125 ;;
esac
