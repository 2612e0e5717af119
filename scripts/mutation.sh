#!/usr/bin/env bash
# Mutation testing of the formula modules against the fast unit tests (mutmut 2).
#
#   scripts/mutation.sh [module ...]     default: every module in MODULES below
#
# Each module is mutated in place, one mutant at a time, and its own fast tests run
# against each mutant; the report goes to runs/mutation/report.md (counts per module and
# the diff of every surviving mutant). It edits the sources while it runs: run it in a
# clone you are not editing (`make mutation` does it in the current checkout).
set -euo pipefail
cd "$(dirname "$0")/.."

# module | test files | pytest -k expression (empty: all) | numba jit
MODULES=(
  "src/mpc_tracker/mpc_tracker/mpc.py|tests/mpc_tracker/test_mpc.py||off"
  "src/rsu_planner/rsu_planner/ellipse.py|tests/rsu_planner/test_planner.py|ellipse or cheap_bound or vectorised_evaluation or constraint_cases|off"
  "src/vehicle_sim/vehicle_sim/car_following.py|tests/vehicle_sim/test_car_following.py||on"
  "src/rsu_planner/rsu_planner/quintic.py|tests/mpc_tracker/test_mpc.py tests/rsu_planner/test_planner.py|quintic or derivative_table or stage_switch or motion_continuous or vectorised_evaluation or cost_terms|on"
  "src/rsu_planner/rsu_planner/evaluation.py|tests/rsu_planner/test_planner.py|not cli and not modes and not bad_input and not split_evaluation|on"
  "src/vehicle_sim/vehicle_sim/kernels.py|tests/vehicle_sim/test_car_following.py tests/vehicle_sim/test_platoon.py||off"
  "src/vehicle_sim/vehicle_sim/platoon.py|tests/vehicle_sim/test_platoon.py||on"
  "src/vehicle_sim/vehicle_sim/onboard_guard.py|tests/vehicle_sim/test_onboard_guard.py|not over_a_grid|on"
  "src/vehicle_sim/vehicle_sim/fallback.py|tests/vehicle_sim/test_fallback.py tests/integration/test_watchdog.py|not over_the_graph|off"
  "src/rsu_planner/rsu_planner/request_queue.py|tests/integration/test_services.py|planner or queue or request or flood or share|on"
  "src/rsu_planner/rsu_planner/merge_order.py|tests/rsu_planner/test_merge_order.py||off"
  "src/rsu_planner/rsu_planner/merge_coordinator.py|tests/rsu_planner/test_merge_coordinator.py||on"
)
# Message texts, f-strings and decorators (numba's @njit: removing it changes speed, not
# results) are not mutated; every other mutmut 2 mutation type is.
DISABLED_TYPES="string,fstring,decorator"
MAX_ATTEMPTS=20  # restarts of a module's run that mutmut 2.5.1 left stuck (below)

# shellcheck disable=SC1091
source scripts/env.sh >/dev/null
python -m pip install --quiet -r requirements-mutation.txt
export HYPOTHESIS_PROFILE=mutation  # derandomised examples: a mutant's verdict does not depend on the draw

pid=""
module=""
stop() {  # Ctrl-C or TERM: stop the mutmut run this script started and put its module back
  [ -n "$pid" ] && kill -TERM -- "-$pid" 2>/dev/null && wait "$pid" 2>/dev/null
  [ -n "$module" ] && [ -f "$module.bak" ] && mv "$module.bak" "$module"
  exit 130
}
trap stop INT TERM

selected=("$@")
out=runs/mutation
mkdir -p "$out"
[ ${#selected[@]} -eq 0 ] && rm -f .mutmut-cache  # a run of some modules adds to the last report
for entry in "${MODULES[@]}"; do
  IFS='|' read -r module files keyword jit <<<"$entry"
  if [ ${#selected[@]} -gt 0 ] && [[ ! " ${selected[*]} " =~ " $module " ]]; then continue; fi
  runner="python -m pytest -x -q -p no:cacheprovider $files"
  [ -n "$keyword" ] && runner="$runner -k '$keyword'"
  # jit off for the compiled kernels themselves (the scalar-reference tests hold them equal
  # to plain Python; no compile per mutant); on for modules without compiled code, whose
  # mutants leave the kernels' on-disk cache valid (and the planner's tests need the speed)
  [ "$jit" = off ] && runner="env NUMBA_DISABLE_JIT=1 $runner"
  # mutmut 2 counts only exit status 1 as a failing test run: a mutant that breaks the
  # import (pytest's 2) would pass for a survivor, so every failure is made a 1
  runner="sh -c \"$runner || exit 1\""
  echo "[mutation] $module  <-  $runner"
  start=$(date +%s)
  log="$out/$(basename "$module" .py).log"
  : >"$log"
  for attempt in $(seq 1 "$MAX_ATTEMPTS"); do
    # mutmut 2.5.1 can stop forever, or end early, on "Attribute Mutant.line is required" (it
    # finds no cached line for a mutant on a line whose text appears twice in the file); then
    # stop exactly that run (its process group), put the module back from mutmut's own backup
    # and run again: it resumes from the cache, past the mutants it can run
    setsid mutmut run --paths-to-mutate "$module" --runner "$runner" --disable-mutation-types "$DISABLED_TYPES" \
      --simple-output --no-progress >"$log.$attempt" 2>&1 &
    pid=$!
    while kill -0 "$pid" 2>/dev/null; do
      if grep -qs "Attribute Mutant.line is required" "$log.$attempt"; then
        kill -TERM -- "-$pid" 2>/dev/null || true
        break
      fi
      sleep 5
    done
    wait "$pid" 2>/dev/null || true
    stuck=0  # the fault stops mutmut for good or ends it early: either way, resume
    grep -qs "Attribute Mutant.line is required" "$log.$attempt" && stuck=1
    [ -f "$module.bak" ] && mv "$module.bak" "$module"
    cat "$log.$attempt" >>"$log" && rm -f "$log.$attempt"
    [ "$stuck" = 0 ] && break
    echo "[mutation] $module: mutmut stuck (attempt $attempt of $MAX_ATTEMPTS), resuming"
  done
  echo "[mutation] $module done in $(($(date +%s) - start)) s"
done
python scripts/mutation_report.py .mutmut-cache >"$out/report.md"
echo "[mutation] report: $out/report.md"
