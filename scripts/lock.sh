#!/usr/bin/env bash
# Regenerate environment.lock: resolve the project's dependency closure in a
# throw-away virtual environment and pin every package exactly.
#   usage: scripts/lock.sh            (writes environment.lock)
# torch is pinned to the CPU build (torch==2.13.0+cpu, a local version that only
# the on-disk wheel provides), so installing the lock can never fetch a CUDA
# build of torch or any nvidia-*/triton wheel.
set -euo pipefail
cd "$(dirname "$0")/.."
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
python3.11 -m venv "$tmp/venv"
"$tmp/venv/bin/pip" install -q --upgrade pip
"$tmp/venv/bin/pip" install -q "torch==2.13.0+cpu"
"$tmp/venv/bin/pip" install -q -e ".[test]"
{
  echo "# environment.lock: exact pins of the whole dependency closure of swarmscale."
  echo "# Produced by: scripts/lock.sh  (pip freeze --all --exclude-editable of a fresh venv"
  echo "#   after: pip install torch==2.13.0+cpu && pip install -e '.[test]')"
  echo "# Install: make venv  (pip install --no-deps -r environment.lock; pip install --no-deps -e .)"
  echo "# torch is the CPU build that lies on disk; nothing here pulls CUDA, nvidia-* or triton."
  "$tmp/venv/bin/pip" freeze --all --exclude-editable | grep -v -E '^(swarmscale)(==| @)' | sort -f
} > environment.lock
if grep -i -E '^(nvidia-|triton)' environment.lock; then
  echo "lock: a CUDA/nvidia/triton package slipped into the lock" >&2
  exit 1
fi
echo "wrote environment.lock ($(grep -vc '^#' environment.lock) packages)"
