#!/usr/bin/env bash
# Regenerate the MCAP logs under tests/data/ from a real closed-loop run of the node graph
# (the paper's default scenario; selected and baseline plans). Run after changing a model,
# the planner or the tracker: tests/integration/test_replay.py replays these files.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
scripts/setup.sh
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
scripts/in_env.sh paretolane demo --out "$out" >/dev/null
cp "$out/latest/run.mcap" tests/data/paper_default_selected.mcap
cp "$out/latest/baseline.mcap" tests/data/paper_default_baseline.mcap
ls -l tests/data/*.mcap
