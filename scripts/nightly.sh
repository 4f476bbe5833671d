#!/usr/bin/env bash
# Nightly regression gate: run experiments/nightly.yaml from scratch and
# compare it with the committed baseline results/baselines/nightly. The
# markdown comparison (ready for a pull-request comment) goes to a file and
# to stdout.
#
# Usage: scripts/nightly.sh [REPORT.md] [compare flags...]
#   REPORT.md      where the markdown goes (default: nightly-comparison.md)
#   compare flags  passed on, e.g. --rule control_effort=either,rtol=0.05
# Environment: JOBS (worker threads, default 2), NIGHTLY_OUT (keep the
# results there instead of a temporary directory that is removed).
#
# Exit status, that of `compare`: 0 nothing regressed, 1 something did (or
# a run went missing, or the baseline is of another MODEL_VERSION), 2 bad
# input (the experiment, the baseline or a flag).
set -uo pipefail
cd "$(dirname "$0")/.."

report="${1:-nightly-comparison.md}"
[[ $# -gt 0 ]] && shift

cargo build --release --quiet || exit 2
bin="${CARGO_TARGET_DIR:-target}/release/neurointerface"
if [[ -n "${NIGHTLY_OUT:-}" ]]; then
  out="$NIGHTLY_OUT"
  # Nothing from an earlier build: no stored runs, no cached networks.
  rm -rf "$out/nightly" "$out/cache"
else
  out=$(mktemp -d)
  trap 'rm -rf "$out"' EXIT
fi

"$bin" run experiments/nightly.yaml --out "$out" --quiet --jobs "${JOBS:-2}"
run_status=$?
if [[ $run_status -eq 2 ]]; then
  echo "nightly: the experiment was refused (exit 2)" >&2
  exit 2
fi
# A failed run (exit 1 of `run`) is in the table as `failed`: compare reports it.

"$bin" compare "$out/nightly" results/baselines/nightly --format markdown "$@" > "$report"
status=$?
cat "$report"
echo "nightly: comparison written to $report (exit $status)" >&2
exit $status
