#!/usr/bin/env bash
# Run the suite N times in a row under the CI profile (issue 14: "green 20 times in a
# row"), stopping at the first failure. One line per run: number, exit code, seconds,
# pytest's summary line. Usage: tools/repeat_suite.sh [N] [LOG]
#
#   tools/repeat_suite.sh 20 /tmp/green.log
set -u
n="${1:-20}"
log="${2:-/dev/stdout}"
cd "$(dirname "$0")/.."
export CI=true HYPOTHESIS_PROFILE=ci UMBRA_REQUIRE_GL=1
echo "# $(git rev-parse --short HEAD) $(date -u +%FT%TZ): $n runs of: python -m pytest -q -n auto --dist loadfile" >> "$log"
for i in $(seq 1 "$n"); do
  t0=$(date +%s)
  out=$(python -m pytest -q -n auto --dist loadfile -p no:cacheprovider 2>&1)
  rc=$?
  echo "run $i rc=$rc $(( $(date +%s) - t0 ))s $(printf '%s\n' "$out" | tail -1)" >> "$log"
  if [ "$rc" -ne 0 ]; then
    printf '%s\n' "$out" | grep -E "^(FAILED|ERROR)" >> "$log"
    exit "$rc"
  fi
done
echo "all $n runs green" >> "$log"
