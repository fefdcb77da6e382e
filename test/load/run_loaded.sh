#!/usr/bin/env bash
# The closed loop on a busy machine: every scenario rostest and the demo, with the machine as it is
# (--idle) or with two stress-ng CPU hogs (one per core of this 2-core machine; the default).
# Records pass / fail, wall time, the achieved real-time factor and the lock-step counts per run
# in OUT/results.tsv (and prints them).
#
#   test/load/run_loaded.sh [--idle] [--out DIR] [--tests "scenario_follow scenario_faults"]
#                           [--no-demo] [--free-run-demo] [--hogs N]
#
# The demo is what `make demo` runs after `make setup` (scripts/run_demo), with its output in
# OUT/demo and a ROS master of its own (--port), so that it shares nothing with a `make demo` or
# rostest someone else runs meanwhile; --free-run-demo runs it a second time without lock-step
# (the behaviour before issue 13) for comparison. stress-ng comes from Debian
# (apt-get install -y stress-ng); the hogs get a bounded --timeout and are stopped by PID when
# this script ends, on success, failure or Ctrl-C. Source the workspace first:
#   source .ws/devel/setup.bash && source .venv/bin/activate
set -euo pipefail

REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
MODE=loaded
OUT=""
TESTS="scenario_follow scenario_distractors scenario_lost_found scenario_gestures scenario_faults scenario_drift"
DEMO=1
FREE_RUN_DEMO=0
HOGS=2
RUN_TIMEOUT=700          # wall s per rostest / demo run
STRESS_TIMEOUT=3600      # wall s at most for the hogs, whatever happens to this script

while [ $# -gt 0 ]; do
  case "$1" in
    --idle) MODE=idle ;;
    --out) OUT="$2"; shift ;;
    --tests) TESTS="$2"; shift ;;
    --no-demo) DEMO=0 ;;
    --free-run-demo) FREE_RUN_DEMO=1 ;;
    --hogs) HOGS="$2"; shift ;;
    -h|--help) sed -n '2,17p' "$0"; exit 0 ;;
    *) echo "run_loaded.sh: unknown argument $1 (see --help)" >&2; exit 2 ;;
  esac
  shift
done
OUT="${OUT:-/tmp/followme_load_${MODE}_$(date +%Y%m%d_%H%M%S)}"
mkdir -p "$OUT"
command -v rostest >/dev/null || { echo "run_loaded.sh: no rostest: source .ws/devel/setup.bash first" >&2; exit 2; }

STRESS_PID=""
stop_hogs() {
  if [ -n "$STRESS_PID" ] && kill -0 "$STRESS_PID" 2>/dev/null; then
    kill -TERM "$STRESS_PID" 2>/dev/null || true
    wait "$STRESS_PID" 2>/dev/null || true
    echo "[load] stress-ng ($STRESS_PID) stopped"
  fi
  STRESS_PID=""
}
trap stop_hogs EXIT
trap 'echo "[load] interrupted"; exit 130' INT TERM      # the EXIT trap then stops the hogs

if [ "$MODE" = loaded ]; then
  command -v stress-ng >/dev/null || { echo "run_loaded.sh: stress-ng missing: apt-get install -y stress-ng" >&2; exit 2; }
  stress-ng --cpu "$HOGS" --cpu-method matrixprod --timeout "${STRESS_TIMEOUT}s" --quiet &
  STRESS_PID=$!
  sleep 2
  kill -0 "$STRESS_PID" 2>/dev/null || { echo "run_loaded.sh: stress-ng did not start" >&2; exit 1; }
  echo "[load] stress-ng --cpu $HOGS running (pid $STRESS_PID, at most ${STRESS_TIMEOUT} s)"
fi

free_port() { python3 -c 'import socket; s = socket.socket(); s.bind(("", 0)); print(s.getsockname()[1])'; }

RESULTS="$OUT/results.tsv"
printf 'mode\trun\tresult\twall_s\tload_1min\treal_time_factor\tfinal_distance_m\tstates_visited\tlockstep_timeouts\tlockstep_lost\n' > "$RESULTS"

# result lines from a log with the monitor's "done: {metrics}" lines (the demo has one per scenario;
# its rows give each scenario's own launch wall time from the demo's metrics.json)
record() {
  local run="$1" result="$2" wall="$3" load="$4" log="$5" demo_metrics="${6:-}"
  python3 - "$MODE" "$run" "$result" "$wall" "$load" "$log" "$demo_metrics" >> "$RESULTS" <<'PY'
import json, os, re, sys
mode, run, result, wall, load, log, demo_metrics = sys.argv[1:]
done = []
for line in open(log, errors="replace"):
    m = re.search(r"scenario_monitor: \[(\w+)\] done: (\{.*\})", line)
    if m:
        done.append((m.group(1), json.loads(m.group(2))))
walls = {}
if demo_metrics and os.path.isfile(demo_metrics):
    walls = {k: v.get("launch_wall_s") for k, v in json.load(open(demo_metrics)).items()}
for scenario, metrics in done or [("", {})]:
    ls = metrics.get("lockstep") or {}
    consumers = list(ls.get("consumers", {}).values())
    states = ",".join(k for k, _v in sorted(metrics.get("time_in_state_s", {}).items()))
    name = f"{run}:{scenario}" if demo_metrics else run
    print("\t".join(str(x) for x in (mode, name, result, walls.get(scenario, wall), load,
          ls.get("real_time_factor", ""), metrics.get("final_distance_m", ""), states,
          sum(c["timeouts"] for c in consumers), sum(c["lost"] for c in consumers))))
PY
}

load1() { cut -d' ' -f1 /proc/loadavg; }

for t in $TESTS; do
  log="$OUT/$t.log"
  load=$(load1)
  echo "[load] $MODE: rostest followme $t.test (load $load)"
  start=$(date +%s.%N)
  set +e
  timeout "$RUN_TIMEOUT" rostest followme "$t.test" > "$log" 2>&1
  rc=$?
  set -e
  wall=$(python3 -c "import time; print(round(time.time() - $start, 1))")
  if [ $rc -eq 0 ] && grep -q "RESULT: SUCCESS" "$log"; then result=PASS; else result="FAIL(rc=$rc)"; fi
  record "$t" "$result" "$wall" "$load" "$log"
  echo "[load]   $result in $wall s"
done

run_demo() {
  local name="$1"; shift
  local log="$OUT/$name.log" load start rc wall result
  load=$(load1)
  echo "[load] $MODE: scripts/run_demo $* (load $load)"
  start=$(date +%s.%N)
  set +e
  timeout "$RUN_TIMEOUT" python "$REPO/scripts/run_demo" --output "$OUT/$name" --port "$(free_port)" "$@" > "$log" 2>&1
  rc=$?
  set -e
  wall=$(python3 -c "import time; print(round(time.time() - $start, 1))")
  if [ $rc -eq 0 ]; then result=PASS; else result="FAIL(rc=$rc)"; fi
  record "$name" "$result" "$wall" "$load" "$log" "$OUT/$name/metrics.json"
  echo "[load]   $result in $wall s"; grep -A6 "demo summary" "$log" || true
}
[ "$DEMO" = 1 ] && run_demo demo
[ "$FREE_RUN_DEMO" = 1 ] && run_demo demo_free_run --free-run

stop_hogs
echo; column -t -s $'\t' "$RESULTS"
echo "[load] logs and results in $OUT"
