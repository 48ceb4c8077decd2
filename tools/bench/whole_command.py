#!/usr/bin/env python3
"""Whole-command benchmark: nav's commands against the Python yardsticks, pair by pair.

    /usr/bin/python3 tools/bench/whole_command.py --nav build/tools/nav --out RESULTS_DIR \
        [--cache DIR] [--drives 15min,1h] [--formats csv,bag] \
        [--commands inspect,closed-form,optimise,run] [--repeats 3] [--shared ../shared]

Drives are simulated by `nav simulate` (kept in --cache): a donuts recording and city drives of
15 minutes and 1 hour at 40 Hz, written as bagpy CSV exports shaped like the real ones (62
columns with the covariance tuples, bytes-repr $VNYMR sentences, CR/LF line ends) zipped as
NAME.zip (NAME.imu.csv + NAME.gps.csv), and as uncompressed ROS1 bags of the same drive.

Each nav command is timed as a whole process (wall and CPU, user + system) against its yardstick
in the same repeat, the two alternating which runs first; medians over the repeats and their
ratio (yardstick / nav: above 1 means nav is faster) are written to whole_command.md and
whole_command.json in --out:
  nav closed-form      vs  ../shared/peers/closed_form_peer.py --repeat 1 (whole process)
  nav inspect --json   vs  pandas read_csv of the same (unzipped) CSV files, in-process
  nav inspect --json   vs  rosbag.Bag.read_messages over every message of the bag, in-process
  nav optimise         vs  the closed-form peer (whole process)
  nav run              vs  nav optimise (the target is a ratio of at most 2)
  nav closed-form's "closed-form steps" stage  vs  the peer's in-process numpy pipeline_s
and the share of each stage of nav run (its progress lines). The steps pair compares like work:
nav closed-form's progress line times ClosedFormPipeline::Run alone (calibration, yaws, the
complementary filter, stationary windows, forward velocity, lateral check, lever arm, dead
reckoning), after loading and before the metrics, the GPS-outage evaluation and the files; the
peer's pipeline_s times its run_pipeline (the same steps) after loading, without writing
anything. Both are wall times in one process (the peer's from time.perf_counter; nav's from the
line's "wall X ms", which also gives the CPU time of the steps on all its threads). The peer always reads the CSV
export of the drive; nav reads the zip or the bag. The peer parts are skipped with a message when
--shared has no peers/closed_form_peer.py; the pandas and rosbag parts when the interpreter lacks
them (Debian: python3-pandas, python3-rosbag).
"""

import argparse
import json
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
import zipfile

DRIVES = {"15min": 1, "1h": 4}  # laps of the default city route (about 15 minutes a lap)
CSV_QUIRKS = ["bytes-repr", "csv-crlf", "csv-covariance-tuples"]
TARGETS = {  # pair -> (the ratio the issue asks for, "min" when the ratio must be at least it)
    "closed-form": (10.0, "min"),
    "load-csv": (5.0, "min"),
    "pipeline": (10.0, "min"),
    "optimise": (1.0, "min"),
    "run/optimise": (2.0, "max"),
    "load-bag": (20.0, "min"),
}


def run_timed(cmd, cwd=None):
    """Runs cmd; returns (wall s, CPU s of the child, stdout). Raises on a non-zero exit."""
    start = time.perf_counter()
    with subprocess.Popen(cmd, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT) as p:
        out = p.stdout.read().decode(errors="replace")
        _, status, usage = os.wait4(p.pid, 0)
        p.returncode = os.waitstatus_to_exitcode(status)
    wall = time.perf_counter() - start
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} exited {p.returncode}:\n{out[-2000:]}")
    return wall, usage.ru_utime + usage.ru_stime, out


def simulate(nav, cache, name, route_args, fmt, extra):
    subprocess.run([nav, "simulate", *route_args, "--format", fmt, "--out", cache, "--name", name,
                    "--truth-every", "40", *extra], check=True, stdout=subprocess.DEVNULL)


def zip_csvs(cache, name):
    path = os.path.join(cache, name + ".zip")
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        for stream in ("imu", "gps"):
            z.write(os.path.join(cache, f"{name}.{stream}.csv"), f"{name}.{stream}.csv")
    return path


def make_inputs(nav, repo, cache, drives):
    """Simulates (once, kept in cache) the donuts and the drives; returns their paths."""
    os.makedirs(cache, exist_ok=True)
    quirks = [a for q in CSV_QUIRKS for a in ("--quirk", q)]
    inputs = {}
    for name, laps in [("circles", 0)] + [(d, DRIVES[d]) for d in drives]:
        stem = "circles" if laps == 0 else "drive_" + name
        if laps == 0:
            route = ["--donuts"]
        else:
            route_file = os.path.join(cache, stem + "_route.txt")
            with open(os.path.join(repo, "datasets/default/drive_route.txt")) as f:
                text = f.read()
            with open(route_file, "w") as f:
                f.write(text + (f"\nlaps {laps}\n" if laps > 1 else ""))
            route = ["--route", route_file, "--seed", "5", "--gps-outage", "430:15"]
        zip_path = os.path.join(cache, stem + ".zip")
        bag_path = os.path.join(cache, stem + ".bag")
        if not os.path.exists(zip_path):
            simulate(nav, cache, stem, route, "csv", quirks)
            zip_csvs(cache, stem)
        if not os.path.exists(bag_path):
            simulate(nav, cache, stem, route, "bag", ["--bag-compression", "none"])
        inputs[name] = {
            "zip": zip_path, "bag": bag_path,
            "imu_csv": os.path.join(cache, stem + ".imu.csv"),
            "gps_csv": os.path.join(cache, stem + ".gps.csv"),
            "zip_imu": zip_path + "::" + stem + ".imu.csv",
            "zip_gps": zip_path + "::" + stem + ".gps.csv",
        }
    return inputs


def pandas_load_s(paths):
    """Wall and CPU seconds of pandas read_csv of every path, in this process."""
    import pandas as pd  # noqa: PLC0415 (optional: only this part needs it)
    start, cpu = time.perf_counter(), time.process_time()
    for path in paths:
        pd.read_csv(path, low_memory=False)
    return time.perf_counter() - start, time.process_time() - cpu


def rosbag_read_s(path):
    """Wall and CPU seconds of reading every message of the bag with python3-rosbag."""
    import rosbag  # noqa: PLC0415
    start, cpu = time.perf_counter(), time.process_time()
    with rosbag.Bag(path) as bag:
        for _ in bag.read_messages():
            pass
    return time.perf_counter() - start, time.process_time() - cpu


STAGE = re.compile(r"^\[\s*\d+/\d+\]\s+(.+?)\s{2,}([0-9.]+) s")


# nav closed-form's steps line: "[ 3/5] closed-form steps  0.01 s  wall 6.312 ms, CPU 9.120 ms ..."
STEPS = re.compile(r"closed-form steps\s+[0-9.]+ s\s+wall ([0-9.]+) ms, CPU ([0-9.]+) ms")


def run_stages(output):
    return {m.group(1): float(m.group(2)) for m in map(STAGE.match, output.splitlines()) if m}


def has_module(name):
    try:
        __import__(name)
        return True
    except ImportError:
        return False


class Pairs:
    """Collects, per (drive, format, pair), the nav and yardstick samples of each repeat."""

    def __init__(self):
        self.samples = {}

    def add(self, key, side, wall, cpu=None):
        entry = self.samples.setdefault(key, {"nav": [], "yardstick": [], "nav_cpu": [],
                                              "yardstick_cpu": []})
        entry[side].append(wall)
        if cpu is not None:
            entry[side + "_cpu"].append(cpu)

    def table(self):
        rows = []
        for (drive, fmt, pair, yardstick), s in self.samples.items():
            if not s["nav"] or not s["yardstick"]:
                continue
            nav_s = statistics.median(s["nav"])
            peer_s = statistics.median(s["yardstick"])
            target, kind = TARGETS[pair]
            # run/optimise is nav against nav: the ratio is run / optimise (at most 2).
            ratio = nav_s / peer_s if kind == "max" else peer_s / nav_s
            met = ratio <= target if kind == "max" else ratio >= target
            med = lambda v: statistics.median(v) if v else None  # noqa: E731
            cpu_ratio = None
            if s["nav_cpu"] and s["yardstick_cpu"]:
                nav_cpu, peer_cpu = med(s["nav_cpu"]), med(s["yardstick_cpu"])
                cpu_ratio = nav_cpu / peer_cpu if kind == "max" else peer_cpu / nav_cpu
            rows.append({"drive": drive, "format": fmt, "pair": pair, "yardstick": yardstick,
                         "nav_s": nav_s, "yardstick_s": peer_s, "ratio": ratio,
                         "nav_cpu_s": med(s["nav_cpu"]), "yardstick_cpu_s": med(s["yardstick_cpu"]),
                         "cpu_ratio": cpu_ratio, "repeats": len(s["nav"]),
                         "target": ("<= " if kind == "max" else ">= ") + f"{target:g}",
                         "met": met})
        return rows


def bench_drive(a, nav, inputs, drive, fmt, pairs, stages, work):
    cal, drv = inputs["circles"], inputs[drive]
    nav_cal = cal["zip"] if fmt == "csv" else cal["bag"]
    nav_drv = drv["zip"] if fmt == "csv" else drv["bag"]
    peer_cmd = None
    if a.peer:
        peer_cmd = [a.python, a.peer, "--circles", cal["zip_imu"], "--drive-imu", drv["zip_imu"],
                    "--drive-gps", drv["zip_gps"], "--mag-unit", "G", "--repeat", "1"]
    out_dir = os.path.join(work, "out")
    commands = a.commands
    for repeat in range(a.repeats):
        nav_first = repeat % 2 == 0
        print(f"== {drive} {fmt} repeat {repeat + 1}/{a.repeats}", flush=True)
        if "inspect" in commands:
            files = [drv["imu_csv"], drv["gps_csv"]] if fmt == "csv" else [drv["bag"]]
            pair = "load-csv" if fmt == "csv" else "load-bag"
            ok = has_module("pandas") if fmt == "csv" else has_module("rosbag")

            name = "pandas read_csv, in-process" if fmt == "csv" else \
                "rosbag read_messages, in-process"

            def yard():
                wall, cpu = pandas_load_s(files) if fmt == "csv" else rosbag_read_s(drv["bag"])
                pairs.add((drive, fmt, pair, name), "yardstick", wall, cpu)

            def mine():
                wall, cpu, _ = run_timed([nav, "inspect", "--json", *files])
                pairs.add((drive, fmt, pair, name), "nav", wall, cpu)

            for step in ((mine, yard) if nav_first else (yard, mine)):
                if ok or step is mine:
                    step()
        for command in ("closed-form", "optimise"):
            if command not in commands:
                continue
            key = (drive, fmt, command, "closed_form_peer.py, whole process")
            nav_cmd = [nav, command, "--calibration", nav_cal, "--drive", nav_drv, "--out",
                       out_dir]
            order = ("nav", "peer") if nav_first else ("peer", "nav")
            steps_key = (drive, fmt, "pipeline", "closed_form_peer.py pipeline_s")
            for side in order:
                if side == "nav":
                    wall, cpu, out = run_timed(nav_cmd)
                    pairs.add(key, "nav", wall, cpu)
                    steps = STEPS.search(out)
                    if command == "closed-form" and steps:
                        pairs.add(steps_key, "nav", float(steps.group(1)) / 1e3,
                                  float(steps.group(2)) / 1e3)
                elif peer_cmd:
                    wall, cpu, out = run_timed(peer_cmd)
                    pairs.add(key, "yardstick", wall, cpu)
                    if command == "closed-form":
                        pipeline_s = json.loads(out[out.index("{"):])["pipeline_s_median"]
                        pairs.add(steps_key, "yardstick", pipeline_s)
            if command == "optimise" and "run" in commands:
                # The plotting script of this checkout: nav may be a copy outside the build.
                wall, cpu, out = run_timed([nav, "run", "--calibration", nav_cal, "--drive",
                                            nav_drv, "--out", out_dir + "_run", "--plot-script",
                                            os.path.join(a.repo, "tools/plot/nav_plot.py")])
                stage = run_stages(out)
                stages.setdefault((drive, fmt), []).append({"total_s": wall, **stage})
                # nav run against this repeat's nav optimise.
                optimise = pairs.samples[key]["nav"][-1]
                run_key = (drive, fmt, "run/optimise", "nav optimise, whole process")
                pairs.add(run_key, "nav", wall, cpu)
                pairs.add(run_key, "yardstick", optimise, pairs.samples[key]["nav_cpu"][-1])
        shutil.rmtree(out_dir, ignore_errors=True)
        shutil.rmtree(out_dir + "_run", ignore_errors=True)


def stage_table(stages):
    lines = ["| drive | format | stage | median s | share of the total |", "|---|---|---|---:|---:|"]
    for (drive, fmt), runs in stages.items():
        total = statistics.median(r["total_s"] for r in runs)
        names = [k for k in runs[0] if k != "total_s"]
        for name in names:
            s = statistics.median(r.get(name, 0.0) for r in runs)
            lines.append(f"| {drive} | {fmt} | {name} | {s:.2f} | {100 * s / total:.0f} % |")
        lines.append(f"| {drive} | {fmt} | whole process | {total:.2f} | 100 % |")
    return "\n".join(lines)


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    repo = os.path.dirname(os.path.dirname(here))
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--nav", required=True, help="the nav executable")
    ap.add_argument("--out", required=True, help="folder for whole_command.{md,json}")
    ap.add_argument("--cache", default=os.path.join(tempfile.gettempdir(), "nav_bench_cache",
                                                    "whole_command"))
    ap.add_argument("--drives", default="15min,1h")
    ap.add_argument("--formats", default="csv,bag")
    ap.add_argument("--commands", default="inspect,closed-form,optimise,run")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--shared", default=os.path.join(repo, "..", "shared"))
    ap.add_argument("--python", default=sys.executable,
                    help="interpreter of the peer (needs numpy, scipy, pandas)")
    a = ap.parse_args()
    a.repo = repo
    a.commands = a.commands.split(",")
    nav = os.path.abspath(a.nav)
    drives = a.drives.split(",")
    for d in drives:
        if d not in DRIVES:
            sys.exit(f"error: unknown drive '{d}': expected one of {', '.join(DRIVES)}")
    a.peer = os.path.join(a.shared, "peers", "closed_form_peer.py")
    if not os.path.exists(a.peer):
        print(f"note: {a.peer} not found: the closed-form peer pairs are skipped", flush=True)
        a.peer = None
    for module, package in (("pandas", "python3-pandas"), ("rosbag", "python3-rosbag")):
        if not has_module(module):
            print(f"note: {a.python} has no {module} (Debian {package}): its pair is skipped")
    inputs = make_inputs(nav, repo, a.cache, drives)
    pairs, stages = Pairs(), {}
    os.makedirs(a.out, exist_ok=True)
    with tempfile.TemporaryDirectory() as work:
        for drive in drives:
            for fmt in a.formats.split(","):
                bench_drive(a, nav, inputs, drive, fmt, pairs, stages, work)
    rows = pairs.table()
    md = ["| drive | format | pair | nav s (CPU s) | yardstick | yardstick s (CPU s) | ratio "
          "(CPU ratio) | target | met |", "|---|---|---|---:|---|---:|---:|---|---|"]

    def cpu(value, digits=3):
        return f" ({value:.{digits}f})" if value is not None else ""

    for r in rows:
        md.append(f"| {r['drive']} | {r['format']} | {r['pair']} | {r['nav_s']:.3f}"
                  f"{cpu(r['nav_cpu_s'])} | {r['yardstick']} | {r['yardstick_s']:.3f}"
                  f"{cpu(r['yardstick_cpu_s'])} | {r['ratio']:.2f}{cpu(r['cpu_ratio'], 2)} | "
                  f"{r['target']} | {'yes' if r['met'] else 'no'} |")
    text = "\n".join(md) + "\n\nnav run stages:\n\n" + stage_table(stages) + "\n"
    with open(os.path.join(a.out, "whole_command.md"), "w") as f:
        f.write(text)
    with open(os.path.join(a.out, "whole_command.json"), "w") as f:
        json.dump({"pairs": rows, "raw": {"|".join(k): v for k, v in pairs.samples.items()},
                   "stages": {"|".join(k): v for k, v in stages.items()}}, f, indent=1)
    print(text)


if __name__ == "__main__":
    main()
