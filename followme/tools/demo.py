"""`make demo`: run scenarios 1 (follow_l) and 2 (distractors) headless and report them.

Each scenario is one ``roslaunch followme scenario.launch name:=<scenario> exit_when_done:=true``
(the simulator, the real pipeline, the director that calibrates the target and the monitor that
ends the launch when the scenario is over). Progress lines of the director and the monitor are
printed; the full log goes to ``<output>/<scenario>/roslaunch.log``. Then ``<output>/`` gets, per
scenario, ``paths_<scenario>.png`` and ``timeline_<scenario>.png`` and, for all,
``metrics.json``; a one-screen summary closes the run. Exit status 1 when a scenario gave no
metrics or missed its pass criteria.
"""
import argparse
import json
import os
import re
import subprocess
import sys
import time

from followme.package_data import package_root
from followme.sim.metrics import ScenarioRecord
from followme.sim.plots import path_chart, timeline_chart
from followme.sim.scenario import load_scenario

PACKAGE_DIR = package_root()
SCENARIOS = ("follow_l", "distractors")
PROGRESS = re.compile(r"(scenario_(?:monitor|director): .*)|(\[(?:FATAL|ERROR)\].*)")
ANSI = re.compile(r"\x1b\[[0-9;]*m")
FALSE_FOLLOW_BUDGET_S = 1.0


def criteria(metrics):
    """The pass criteria of scenarios 1 and 2 (issue 7) -> list of failed ones (empty: pass)."""
    failed = []
    if metrics["final_distance_m"] > 2.0:
        failed.append("final distance {:.2f} m > 2 m".format(metrics["final_distance_m"]))
    if metrics["min_distance_m"] < metrics["d_safe_m"]:
        failed.append("min distance {:.2f} m < d_safe {:.2f} m".format(metrics["min_distance_m"], metrics["d_safe_m"]))
    if metrics["collisions"]:
        failed.append("%d collisions" % metrics["collisions"])
    if metrics["false_follow_s"] > FALSE_FOLLOW_BUDGET_S or metrics["false_goals"]:
        failed.append("false follow %.1f s, %d goals on a distractor" % (metrics["false_follow_s"], metrics["false_goals"]))
    return failed


def run_scenario(name, output_dir, real_time_factor, rviz):
    """roslaunch one scenario to its end; returns its output folder."""
    folder = os.path.join(output_dir, name)
    os.makedirs(folder, exist_ok=True)
    # a fresh run: no metrics and no calibration profile of an earlier one (the profile and its
    # calibration plot of this run are written to <folder>/profile)
    for stale in ("metrics.json", "timeline.json", os.path.join("profile", "target.npz")):
        if os.path.exists(os.path.join(folder, stale)):
            os.remove(os.path.join(folder, stale))
    scenario = load_scenario(os.path.join(PACKAGE_DIR, "test", "scenarios", name + ".yaml"))
    command = ["roslaunch", "followme", "scenario.launch", "name:=" + name, "exit_when_done:=true",
               f"real_time_factor:={real_time_factor:g}", "output_dir:=" + folder,
               "profile_dir:=" + os.path.join(folder, "profile"), "calibration_plot:=true",
               "rviz:=" + ("true" if rviz else "false")]
    print(f"== {name}: {scenario.duration:.0f} s of simulated time at {real_time_factor:g}x real time (log: {folder}/roslaunch.log)", flush=True)
    limit = scenario.duration / real_time_factor + 180.0
    with open(os.path.join(folder, "roslaunch.log"), "w") as log:
        process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                                   bufsize=1)
        start = time.monotonic()
        for line in process.stdout:
            log.write(line)
            match = PROGRESS.search(ANSI.sub("", line))
            if match:
                print("   " + match.group(0).strip(), flush=True)
            if time.monotonic() - start > limit:
                print(f"   timed out after {limit:.0f} s", flush=True)
                process.terminate()
                break
        process.wait()
    return folder


def report(names, output_dir):
    """Figures + metrics.json for the runs in ``output_dir``; returns {name: metrics or None}."""
    results = {}
    for name in names:
        folder = os.path.join(output_dir, name)
        try:
            with open(os.path.join(folder, "metrics.json")) as handle:
                metrics = json.load(handle)
            with open(os.path.join(folder, "timeline.json")) as handle:
                record = ScenarioRecord.from_timeline(json.load(handle))
        except OSError:
            results[name] = None
            continue
        scenario = load_scenario(os.path.join(PACKAGE_DIR, "test", "scenarios", name + ".yaml"))
        path_chart(record, scenario, os.path.join(output_dir, f"paths_{name}.png"), metrics)
        timeline_chart(record, scenario, os.path.join(output_dir, f"timeline_{name}.png"))
        results[name] = metrics
    with open(os.path.join(output_dir, "metrics.json"), "w") as handle:
        json.dump({k: v for k, v in results.items() if v is not None}, handle, indent=1, sort_keys=True)
    return results


def summary(results, output_dir, wall_s):
    """The one-screen summary; returns whether every scenario passed."""
    ok = True
    print(f"\n== FollowMe demo summary ({wall_s:.0f} s wall) ==")
    print("%-12s %8s %8s %9s %6s %8s %8s  %s" % ("scenario", "final m", "min m", "false s", "coll", "goals",
                                                 "perc Hz", "time in state (s)"))
    for name, m in results.items():
        if m is None:
            ok = False
            print("%-12s  NO METRICS: see %s/roslaunch.log" % (name, os.path.join(output_dir, name)))
            continue
        states = ", ".join("{} {:.0f}".format(*kv) for kv in sorted(m["time_in_state_s"].items()))
        print("%-12s %8.2f %8.2f %9.1f %6d %8d %8.1f  %s" % (name, m["final_distance_m"], m["min_distance_m"],
                                                            m["false_follow_s"], m["collisions"], m["goals"],
                                                            m["perception_hz"], states))
        failed = criteria(m)
        ok = ok and not failed
        print("%-12s %s" % ("", "PASS" if not failed else "FAIL: " + "; ".join(failed)))
    print(f"figures and metrics.json in {output_dir}")
    return ok


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output", default=os.path.join(os.getcwd(), "demo_output"), help="output folder")
    parser.add_argument("--real-time-factor", type=float, default=2.0, help="simulated s per wall s")
    parser.add_argument("--rviz", action="store_true", help="open config/followme.rviz during each run")
    parser.add_argument("--scenarios", nargs="+", default=list(SCENARIOS), choices=SCENARIOS)
    args, _ros_args = parser.parse_known_args(argv)
    output_dir = os.path.abspath(args.output)
    os.makedirs(output_dir, exist_ok=True)
    start = time.monotonic()
    for name in args.scenarios:
        run_scenario(name, output_dir, args.real_time_factor, args.rviz)
    results = report(args.scenarios, output_dir)
    return 0 if summary(results, output_dir, time.monotonic() - start) else 1


if __name__ == "__main__":
    sys.exit(main())
