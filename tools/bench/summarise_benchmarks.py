#!/usr/bin/env python3
"""Summarises nav_bench JSON results (tools/bench/run_benchmarks.sh) as Markdown tables.

    summarise_benchmarks.py RESULT.json [RESULT.json ...]

Prints every benchmark (wall, CPU, load average of its run), then for the BM_Scale/<stage>/<size>
benchmarks: time and peak memory per stage and size, growth factors between sizes (the ratio of
the CPU times divided by the ratio of the drive lengths: 1.0 is linear growth), reading time over
the time of cat on the same files, the closed-form pipeline over its one-pass memory-bandwidth
bound, the joint smoother's Jacobian / linear-solver shares and the linear-solver settings.
Standard library only.
"""
import json
import sys

SIZES = ["10min_40Hz", "1h_40Hz", "4h_40Hz", "24h_40Hz", "1h_200Hz"]
HOURS = {"10min_40Hz": 1 / 6, "1h_40Hz": 1.0, "4h_40Hz": 4.0, "24h_40Hz": 24.0, "1h_200Hz": 1.0}
SAMPLES_RATIO = {  # (bigger, smaller): ratio of IMU sample counts
    ("1h_40Hz", "10min_40Hz"): 6.0,
    ("4h_40Hz", "1h_40Hz"): 4.0,
    ("24h_40Hz", "4h_40Hz"): 6.0,
    ("1h_200Hz", "1h_40Hz"): 5.0,
}
TO_MS = {"ns": 1e-6, "us": 1e-3, "ms": 1.0, "s": 1e3}


def load(paths):
    rows = []
    for path in paths:
        with open(path) as f:
            data = json.load(f)
        load_avg = data.get("context", {}).get("load_avg", [])
        for b in data.get("benchmarks", []):
            if b.get("run_type") == "aggregate" and b.get("aggregate_name") != "mean":
                continue
            if b.get("error_occurred"):
                b["real_ms"] = b["cpu_ms"] = float("nan")
            else:
                unit = TO_MS[b.get("time_unit", "ns")]
                b["real_ms"] = b["real_time"] * unit
                b["cpu_ms"] = b["cpu_time"] * unit
            b["load_avg"] = load_avg
            b["base_name"] = b.get("run_name", b["name"])
            rows.append(b)
    return rows


def fmt_ms(ms):
    if ms != ms:
        return "error"
    if ms >= 1000:
        return "%.2f s" % (ms / 1000)
    if ms >= 10:
        return "%.1f ms" % ms
    return "%.2f ms" % ms


def main(paths):
    rows = load(paths)
    print("## Every benchmark\n")
    print("| benchmark | wall | CPU | iterations | load average (1, 5, 15 min) |")
    print("|---|---:|---:|---:|---|")
    for b in rows:
        print("| `%s` | %s | %s | %d | %s |" % (
            b["name"], fmt_ms(b["real_ms"]), fmt_ms(b["cpu_ms"]), b.get("iterations", 0),
            ", ".join("%.2f" % x for x in b["load_avg"])))

    scale = {}
    for b in rows:
        parts = b["base_name"].split("/")[:3]  # without /iterations:1, /real_time, ...
        if parts[0] == "BM_Scale" and len(parts) == 3:
            scale[(parts[1], parts[2])] = b
    if not scale:
        return
    stages = []
    for (stage, _) in scale:
        if stage not in stages:
            stages.append(stage)

    print("\n## Scale: CPU time (wall) and peak extra memory per stage and size\n")
    sizes = [s for s in SIZES if any((st, s) in scale for st in stages)]
    print("| stage | " + " | ".join(sizes) + " |")
    print("|---|" + "---:|" * len(sizes))
    for stage in stages:
        cells = []
        for size in sizes:
            b = scale.get((stage, size))
            if b is None:
                cells.append("")
                continue
            cell = "%s (%s)" % (fmt_ms(b["cpu_ms"]), fmt_ms(b["real_ms"]))
            if "peak_extra_MB" in b:
                cell += ", +%.0f MB" % b["peak_extra_MB"]
            cells.append(cell)
        print("| %s | %s |" % (stage, " | ".join(cells)))

    print("\n## Scale: growth factors (CPU time ratio / data ratio; 1.0 = linear)\n")
    pairs = [p for p in SAMPLES_RATIO if any((st, p[0]) in scale for st in stages)]
    print("| stage | " + " | ".join("%s / %s" % p for p in pairs) + " |")
    print("|---|" + "---:|" * len(pairs))
    for stage in stages:
        cells = []
        for big, small in pairs:
            a, b = scale.get((stage, big)), scale.get((stage, small))
            if a is None or b is None or not b["cpu_ms"] > 0:
                cells.append("")
                continue
            ratio = a["cpu_ms"] / b["cpu_ms"]
            cells.append("%.2fx (%.2f)" % (ratio, ratio / SAMPLES_RATIO[(big, small)]))
        print("| %s | %s |" % (stage, " | ".join(cells)))

    print("\n## Reading against cat of the same cached files (wall time)\n")
    print("| format | size | file | read wall | read CPU | cat wall | read / cat (wall) |")
    print("|---|---|---:|---:|---:|---:|---:|")
    for stage in stages:
        if not stage.startswith("read_"):
            continue
        fmt = stage[len("read_"):]
        for size in sizes:
            r, c = scale.get((stage, size)), scale.get(("cat_" + fmt, size))
            if r is None or c is None:
                continue
            print("| %s | %s | %.0f MB | %s | %s | %s | %.1f |" % (
                fmt, size, r.get("file_MB", 0), fmt_ms(r["real_ms"]), fmt_ms(r["cpu_ms"]),
                fmt_ms(c["real_ms"]), r["real_ms"] / c["real_ms"]))

    print("\n## Closed-form pipeline against one streaming pass over its bytes\n")
    print("| size | pipeline CPU | bound CPU | pass | pipeline / bound |")
    print("|---|---:|---:|---:|---:|")
    for size in sizes:
        p, q = scale.get(("closed_form", size)), scale.get(("closed_form_bound", size))
        if p is None or q is None:
            continue
        print("| %s | %s | %s | %.0f MB | %.1f |" % (size, fmt_ms(p["cpu_ms"]), fmt_ms(q["cpu_ms"]),
                                                   q.get("pass_MB", 0), p["cpu_ms"] / q["cpu_ms"]))

    print("\n## Joint smoother: where Ceres' time goes\n")
    print("| size | CPU | iterations | Jacobians | residuals | linear solver | Jacobian share |"
          " linear share |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for size in sizes:
        b = scale.get(("joint_smoother", size))
        if b is None:
            continue
        print("| %s | %s | %d | %.2f s | %.2f s | %.2f s | %.0f %% | %.0f %% |" % (
            size, fmt_ms(b["cpu_ms"]), b.get("ceres_iterations", 0), b.get("jacobian_s", 0),
            b.get("residual_s", 0), b.get("linear_solver_s", 0),
            100 * b.get("jacobian_share", 0), 100 * b.get("linear_solver_share", 0)))

    settings = [b for b in rows if b["base_name"].startswith("BM_JointSolver/")]
    if settings:
        print("\n## Joint smoother linear-solver settings\n")
        print("| setting | size | wall | CPU (all threads) | iterations | linear solver |"
              " final cost |")
        print("|---|---|---:|---:|---:|---:|---:|")
        for b in settings:
            _, name, size = b["base_name"].split("/")[:3]
            print("| %s | %s | %s | %s | %d | %.2f s | %.6g |" % (
                name, size, fmt_ms(b["real_ms"]), fmt_ms(b["cpu_ms"]),
                b.get("ceres_iterations", 0), b.get("linear_solver_s", 0),
                b.get("final_cost", float("nan"))))


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
