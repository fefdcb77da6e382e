"""`make demo`: run scenarios 1 (follow_l) and 2 (distractors) headless and report them.

Each scenario is one ``roslaunch followme scenario.launch name:=<scenario> exit_when_done:=true``
(the simulator, the real pipeline, the director that calibrates the target and the monitor that
ends the launch when the scenario is over), in lock-step by default (the simulator's clock waits
for perception and the gesture node after every frame, so a busy machine changes the wall time,
not the outcome; ``--free-run`` lets the clock run at the real-time factor instead). Progress
lines of the director, the monitor and the lock-step handshake are printed; the full log goes to
``<output>/<scenario>/roslaunch.log``. Then ``<output>/`` gets, per scenario,
``paths_<scenario>.png`` and ``timeline_<scenario>.png`` and, for all, ``metrics.json`` (each
scenario's metrics with its ``launch_wall_s``); a one-screen summary closes the run. Exit status 1
when a scenario gave no metrics or missed its pass criteria.

Each scenario also runs rviz (config/followme.rviz) on a private Xvfb display and saves
``<output>/<scenario>_rviz.png`` while following (:mod:`followme.tools.rviz_screenshot`; the
line "rviz screenshot: ..." says how much of the 3D view is not background). Without Xvfb or rviz
(or with ``--no-screenshot``) the screenshot is skipped with a line saying why; ``--rviz`` opens
rviz on your own display instead.

``--repeat N`` runs each scenario N times (``<output>/<scenario>``, ``<scenario>_run2``, ...) and
checks that every run agrees with the first within :mod:`followme.sim.repeatability`'s
tolerances (exit status 1 otherwise): ``scripts/run_demo --scenarios follow_l --repeat 2``.
"""
import argparse
import json
import os
import re
import subprocess
import sys
import time

from followme.package_data import package_root
from followme.sim import repeatability
from followme.sim.metrics import ScenarioRecord
from followme.sim.plots import path_chart, timeline_chart
from followme.sim.scenario import load_scenario
from followme.tools import rviz_screenshot

PACKAGE_DIR = package_root()
SCENARIOS = ("follow_l", "distractors")
PROGRESS = re.compile(r"(scenario_(?:monitor|director): .*)|(sim_node: lock-step: .*)"
                      r"|(\[(?:FATAL|ERROR)\].*)")
ANSI = re.compile(r"\x1b\[[0-9;]*m")
# rviz under Mesa (Xvfb) reports a harmless shader-link warning at start ("active samplers with a
# different type refer to the same texture image unit"): kept in the log, not echoed as an error
HARMLESS = re.compile(r"rviz/glsl\d+/")
FALSE_FOLLOW_BUDGET_S = 1.0
SLOWEST_FACTOR = 0.2     # a run gets duration / this + START_S of wall time before it is stopped
START_S = 120.0


STOPPED_SHARE_MAX = 0.10     # stopped_while_target_moves with the real move_base
AMCL_ERROR_MAX_M = 0.15


def criteria(metrics):
    """The pass criteria of scenarios 1 and 2 (issue 7) -> list of failed ones (empty: pass)."""
    failed = []
    if metrics["final_distance_m"] > 2.0:
        failed.append(f"final distance {metrics['final_distance_m']:.2f} m > 2 m")
    if metrics["min_distance_m"] < metrics["d_safe_m"]:
        failed.append(f"min distance {metrics['min_distance_m']:.2f} m "
                      f"< d_safe {metrics['d_safe_m']:.2f} m")
    if metrics["collisions"]:
        failed.append(f"{metrics['collisions']} collisions")
    if metrics["false_follow_s"] > FALSE_FOLLOW_BUDGET_S or metrics["false_goals"]:
        failed.append(f"false follow {metrics['false_follow_s']:.1f} s, "
                      f"{metrics['false_goals']} goals on a distractor")
    if metrics.get("navigation") == "move_base":      # issue 25: the real stack's targets
        if metrics.get("aborted_goals"):
            failed.append(f"{metrics['aborted_goals']} aborted goals")
        stopped = metrics.get("stopped_while_target_moves")
        if stopped is not None and stopped > STOPPED_SHARE_MAX:
            failed.append(f"stopped while the target walks {stopped:.2f} of the time "
                          f"> {STOPPED_SHARE_MAX}")
        error = metrics.get("localisation_error_mean_m")
        if error is None or error > AMCL_ERROR_MAX_M:
            failed.append(f"AMCL mean error {error} m > {AMCL_ERROR_MAX_M} m")
    lockstep = metrics.get("lockstep") or {}
    troubled = [k for k, c in lockstep.get("consumers", {}).items() if c["timeouts"] or c["lost"]]
    if troubled:
        failed.append(f"not in lock-step throughout: {', '.join(troubled)} "
                      f"(see metrics.json lockstep)")
    return failed


def start_display(args):
    """The Xvfb display for the screenshots, or None (a line says why)."""
    if args.rviz or args.no_screenshot:
        return None
    why = rviz_screenshot.unavailable()
    if not why:
        try:
            return rviz_screenshot.VirtualDisplay()
        except OSError as exc:
            why = str(exc)
    print(f"rviz screenshots skipped: {why}", flush=True)
    return None


def take_screenshot(display, path):
    """Grab ``display`` into ``path`` and print one line about it."""
    content = rviz_screenshot.grab(display.name, path)
    if content is None:
        print(f"   rviz screenshot failed: no image from {display.name}", flush=True)
    else:
        verdict = "looks blank" if content < rviz_screenshot.MIN_CONTENT else "ok"
        print(f"   rviz screenshot: {path} ({content:.0%} of the 3D view not background: "
              f"{verdict})", flush=True)


def run_scenario(name, folder, args, display=None):
    """roslaunch one scenario to its end, into ``folder``; returns its wall time (s).
    With ``display`` (a VirtualDisplay) rviz runs on it and one screenshot is saved next
    to ``folder``."""
    os.makedirs(folder, exist_ok=True)
    # a fresh run: no metrics and no calibration profile of an earlier one (the profile and its
    # calibration plot of this run are written to <folder>/profile)
    for stale in ("metrics.json", "timeline.json", os.path.join("profile", "target.npz")):
        if os.path.exists(os.path.join(folder, stale)):
            os.remove(os.path.join(folder, stale))
    scenario = load_scenario(os.path.join(PACKAGE_DIR, "test", "scenarios", name + ".yaml"))
    command = ["roslaunch"] + (["-p", str(args.port)] if args.port else []) + [
        "followme", "scenario.launch", "name:=" + name, "exit_when_done:=true",
        f"real_time_factor:={args.real_time_factor:g}", "output_dir:=" + folder,
        "profile_dir:=" + os.path.join(folder, "profile"), "calibration_plot:=true",
        "lockstep:=" + ("false" if args.free_run else "true"), "navigation:=" + args.navigation,
        "rviz:=" + ("true" if args.rviz or display is not None else "false")]
    mode = ("free-running" if args.free_run else "lock-step") + f", {args.navigation}"
    print(f"== {name}: {scenario.duration:.0f} s of simulated time, {mode}, "
          f"at most {args.real_time_factor:g}x real time (log: {folder}/roslaunch.log)",
          flush=True)
    limit = scenario.duration / SLOWEST_FACTOR + START_S
    env = (dict(os.environ, ROS_MASTER_URI=f"http://localhost:{args.port}") if args.port
           else dict(os.environ))
    if display is not None:
        env["DISPLAY"] = display.name
    shot = None if display is None else os.path.join(os.path.dirname(folder),
                                                     f"{os.path.basename(folder)}_rviz.png")
    start = time.monotonic()
    with open(os.path.join(folder, "roslaunch.log"), "w") as log:
        process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                   text=True, bufsize=1, env=env)
        for line in process.stdout:
            log.write(line)
            match = PROGRESS.search(ANSI.sub("", line))
            if match and not HARMLESS.search(line):
                print("   " + match.group(0).strip(), flush=True)
            if shot is not None and rviz_screenshot.wanted(ANSI.sub("", line)):
                take_screenshot(display, shot)
                shot = None
            if time.monotonic() - start > limit:
                print(f"   timed out after {limit:.0f} s", flush=True)
                process.terminate()
                break
        process.wait()
    return time.monotonic() - start


def load_run(folder):
    """(metrics, ScenarioRecord) of a finished run, or None when it left no metrics."""
    try:
        with open(os.path.join(folder, "metrics.json")) as handle:
            metrics = json.load(handle)
        with open(os.path.join(folder, "timeline.json")) as handle:
            record = ScenarioRecord.from_timeline(json.load(handle))
    except OSError:
        return None
    return metrics, record


def report(names, output_dir, walls):
    """Figures + metrics.json for the runs in ``output_dir``; returns {name: metrics or None}."""
    results = {}
    for name in names:
        run = load_run(os.path.join(output_dir, name))
        if run is None:
            results[name] = None
            continue
        metrics, record = run
        scenario = load_scenario(os.path.join(PACKAGE_DIR, "test", "scenarios", name + ".yaml"))
        path_chart(record, scenario, os.path.join(output_dir, f"paths_{name}.png"), metrics)
        timeline_chart(record, scenario, os.path.join(output_dir, f"timeline_{name}.png"))
        results[name] = dict(metrics, launch_wall_s=round(walls[name], 1))
    with open(os.path.join(output_dir, "metrics.json"), "w") as handle:
        json.dump({k: v for k, v in results.items() if v is not None}, handle, indent=1,
                  sort_keys=True)
    return results


def summary(results, output_dir, wall_s):
    """The one-screen summary; returns whether every scenario passed."""
    ok = True
    print(f"\n== FollowMe demo summary ({wall_s:.0f} s wall) ==")
    print(f"{'scenario':<12} {'final m':>8} {'min m':>8} {'false s':>9} {'coll':>6} {'goals':>8} "
          f"{'perc Hz':>8} {'wall s':>7} {'x real':>7}  time in state (s)")
    for name, m in results.items():
        if m is None:
            ok = False
            print(f"{name:<12}  NO METRICS: see {os.path.join(output_dir, name)}/roslaunch.log")
            continue
        states = ", ".join(f"{k} {v:.0f}" for k, v in sorted(m["time_in_state_s"].items()))
        factor = (m.get("lockstep") or {}).get("real_time_factor") or 0.0
        print(f"{name:<12} {m['final_distance_m']:8.2f} {m['min_distance_m']:8.2f} "
              f"{m['false_follow_s']:9.1f} {m['collisions']:6d} {m['goals']:8d} "
              f"{m['perception_hz']:8.1f} {m['launch_wall_s']:7.0f} {factor:7.2f}  {states}")
        failed = criteria(m)
        ok = ok and not failed
        print(f"{'':<12} {'PASS' if not failed else 'FAIL: ' + '; '.join(failed)}")
    print(f"figures and metrics.json in {output_dir}")
    return ok


def check_repeatability(names, output_dir, runs):
    """Compare runs 2..N of every scenario with its first; print the differences;
    True if all agree."""
    ok = True
    print(f"\n== repeatability ({runs} runs each; tolerances {repeatability.TOLERANCES}, exact: "
          f"{', '.join(repeatability.EXACT)}) ==")
    for name in names:
        first = load_run(os.path.join(output_dir, name))
        for k in range(2, runs + 1):
            other = load_run(os.path.join(output_dir, f"{name}_run{k}"))
            if first is None or other is None:
                ok = False
                print(f"{name} run {k}: a run left no metrics")
                continue
            diffs = repeatability.differences(first[0], first[1], other[0], other[1])
            problems = repeatability.compare(first[0], first[1], other[0], other[1])
            ok = ok and not problems
            print(f"{name} run 1 vs {k}: {json.dumps(diffs, sort_keys=True)}")
            print(f"{'':<4}{'REPEATABLE' if not problems else 'DIFFERENT: ' + '; '.join(problems)}")
    return ok


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output", default=os.path.join(os.getcwd(), "demo_output"),
                        help="output folder")
    parser.add_argument("--real-time-factor", type=float, default=2.0,
                        help="the most simulated s per wall s")
    parser.add_argument("--navigation", choices=("move_base", "standin"), default="move_base",
                        help="the real move_base + AMCL (default) or the simulator's stand-in")
    parser.add_argument("--free-run", action="store_true",
                        help="no lock-step: the clock does not wait for the pipeline")
    parser.add_argument("--rviz", action="store_true",
                        help="open config/followme.rviz on your display during each run")
    parser.add_argument("--no-screenshot", action="store_true",
                        help="no rviz screenshots "
                             "(default: rviz on a private Xvfb, <output>/<scenario>_rviz.png)")
    parser.add_argument("--scenarios", nargs="+", default=list(SCENARIOS), choices=SCENARIOS)
    parser.add_argument("--repeat", type=int, default=1,
                        help="runs per scenario; > 1 checks their repeatability")
    parser.add_argument("--port", type=int, default=0,
                        help="ROS master port of the runs (0: ROS_MASTER_URI's)")
    args, _ros_args = parser.parse_known_args(argv)
    if args.repeat < 1:
        parser.error(f"--repeat must be >= 1, got {args.repeat}")
    output_dir = os.path.abspath(args.output)
    os.makedirs(output_dir, exist_ok=True)
    start, walls = time.monotonic(), {}
    display = start_display(args)
    try:
        for name in args.scenarios:
            for k in range(1, args.repeat + 1):
                key = name if k == 1 else f"{name}_run{k}"
                walls[key] = run_scenario(name, os.path.join(output_dir, key), args,
                                          display if k == 1 else None)
    finally:
        if display is not None:
            display.close()
    results = report(args.scenarios, output_dir, walls)
    ok = summary(results, output_dir, time.monotonic() - start)
    if args.repeat > 1:
        ok = check_repeatability(args.scenarios, output_dir, args.repeat) and ok
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
