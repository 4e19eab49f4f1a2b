#!/usr/bin/env bash
# Time .ci/run as CI runs it, on a fresh clone with an empty inductor cache.
#
# Usage: scripts/ci-times.sh [REF]     (REF: a commit of this repository, default HEAD)
#
# Clones this repository into a new temporary directory, checks out REF, points
# TORCHINDUCTOR_CACHE_DIR at an empty directory (the fresh-clone condition: every
# learning step compiles once), runs `CI=true bash .ci/run` there and prints the load
# average before and after, .ci/run's own step times (make venv, make test,
# make test-slurm-quick), and the ten slowest tests with their share of the test
# session (scripts/slowest.py). Run it twice for two measurements; the clone, its
# .venv and the log stay in the printed directory.
set -euo pipefail
REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
REF="${1:-HEAD}"
COMMIT="$(git -C "$REPO" rev-parse --verify "$REF^{commit}")"
WORK="$(mktemp -d "${TMPDIR:-/tmp}/swarmscale-ci-times.XXXXXX")"
git clone -q --no-hardlinks "$REPO" "$WORK/clone"
git -C "$WORK/clone" checkout -q "$COMMIT"
export TORCHINDUCTOR_CACHE_DIR="$WORK/inductor-cache"
mkdir -p "$TORCHINDUCTOR_CACHE_DIR"
echo "[ci-times] commit $COMMIT in $WORK/clone; load before: $(cut -d' ' -f1-3 /proc/loadavg)"
start=$SECONDS
rc=0
(cd "$WORK/clone" && CI=true bash .ci/run </dev/null) >"$WORK/ci.log" 2>&1 || rc=$?
wall=$((SECONDS - start))
echo "[ci-times] load after: $(cut -d' ' -f1-3 /proc/loadavg)"
echo "[ci-times] .ci/run exit $rc, $wall s wall ($((wall / 60)) min $((wall % 60)) s)"
grep '^\[ci\] times' "$WORK/ci.log" || tail -n 30 "$WORK/ci.log"
python3 "$REPO/scripts/slowest.py" "$WORK/ci.log" 10 || true
echo "[ci-times] log: $WORK/ci.log"
exit "$rc"
