#!/usr/bin/env python3
"""Figures of a nav sweep (docs/sweep.md) from its results.csv and summary.csv.

    tools/plot/sweep_plot.py SWEEP_DIR [--metrics M1,M2,...] [--out FOLDER] [--dpi 80]

Writes into FOLDER (default SWEEP_DIR/figures):
  metric_vs_<parameter>.png  each chosen metric against the parameter (log axis for a log range;
                             for one-at-a-time designs only the runs with the others at base)
  tornado_<metric>.png       the summary's effect of each parameter on the metric, ranked
  heatmap_<metric>.png       for a grid of exactly two parameters: the metric over the grid
Metrics default to those with the largest effects in summary.csv (up to four).
"""
import argparse
import csv
import math
import os
import re
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def number(text):
    try:
        value = float(text)
        return value if math.isfinite(value) else None
    except (TypeError, ValueError):
        return None


def read_spec(path):
    """design, and per varied key its kind (lin/log/list) and base value, from sweep.spec."""
    design, vary, base, section = "grid", {}, {}, ""
    with open(path) as f:
        for raw in f:
            line = raw.split("#", 1)[0].strip()
            if not line:
                continue
            m = re.match(r"\[(.*)\]", line)
            if m:
                section = m.group(1)
                continue
            key, _, value = (part.strip() for part in line.partition("="))
            if section == "" and key == "design":
                design = value
            elif section == "vary":
                vary[key] = value.split(":", 1)[0] if ":" in value else "list"
            elif section == "base":
                base[key] = value
    return design, vary, base


def safe(name):
    return re.sub(r"[^A-Za-z0-9_.-]", "_", name)


def base_values(rows, params, base):
    """Base value of each parameter: the spec's [base], else the first run's (the OAT base run)."""
    return {p: base.get(p, rows[0]["p." + p]) for p in params}


def metric_vs_parameter(rows, params, kinds, design, bases, metrics, out, dpi):
    for p in params:
        fig, axes = plt.subplots(len(metrics), 1, sharex=True, squeeze=False,
                                 figsize=(5, 1.6 * len(metrics) + 0.8))
        for ax, metric in zip(axes[:, 0], metrics):
            points = []
            for r in rows:
                if r["status"] != "ok":
                    continue
                if design == "oat" and any(r["p." + q] != bases[q] for q in params if q != p):
                    continue
                x, y = number(r["p." + p]), number(r.get("m." + metric))
                if y is not None:
                    points.append((x if x is not None else r["p." + p], y))
            if not points:
                continue
            numeric = all(isinstance(x, float) for x, _ in points)
            if numeric and design != "lhs":
                # Mean over the runs sharing a value (grid: the other parameters' values).
                groups = {}
                for x, y in points:
                    groups.setdefault(x, []).append(y)
                xs = sorted(groups)
                ax.plot(xs, [sum(groups[x]) / len(groups[x]) for x in xs], "o-")
            else:
                ax.plot([x for x, _ in points], [y for _, y in points], "o", ms=3)
            ax.set_ylabel(metric, fontsize=7)
            ax.grid(alpha=0.3)
            if kinds.get(p) == "log":
                ax.set_xscale("log")
        axes[-1, 0].set_xlabel(p)
        fig.tight_layout()
        fig.savefig(os.path.join(out, f"metric_vs_{safe(p)}.png"), dpi=dpi)
        plt.close(fig)


def tornado(summary, metrics, out, dpi):
    for metric in metrics:
        rows = [r for r in summary if r["metric"] == metric and number(r["effect"]) is not None]
        if not rows:
            continue
        rows.sort(key=lambda r: number(r["effect"]))
        fig, ax = plt.subplots(figsize=(5, 0.4 * len(rows) + 1.2))
        ax.barh([r["parameter"] for r in rows], [number(r["effect"]) for r in rows], color="C0")
        ax.set_xlabel(f"effect ({rows[0]['method']})")
        ax.set_title(metric, fontsize=9)
        fig.tight_layout()
        fig.savefig(os.path.join(out, f"tornado_{safe(metric)}.png"), dpi=dpi)
        plt.close(fig)


def heatmap(rows, params, metrics, out, dpi):
    px, py = params
    xs = sorted({r["p." + px] for r in rows}, key=lambda v: (number(v) is None, number(v), v))
    ys = sorted({r["p." + py] for r in rows}, key=lambda v: (number(v) is None, number(v), v))
    for metric in metrics:
        grid = [[float("nan")] * len(xs) for _ in ys]
        for r in rows:
            y = number(r.get("m." + metric)) if r["status"] == "ok" else None
            if y is not None:
                grid[ys.index(r["p." + py])][xs.index(r["p." + px])] = y
        fig, ax = plt.subplots(figsize=(5, 3.6))
        image = ax.imshow(grid, origin="lower", aspect="auto", cmap="viridis")
        ax.set_xticks(range(len(xs)), xs, fontsize=7, rotation=45)
        ax.set_yticks(range(len(ys)), ys, fontsize=7)
        ax.set_xlabel(px)
        ax.set_ylabel(py)
        ax.set_title(metric, fontsize=9)
        fig.colorbar(image, ax=ax)
        fig.tight_layout()
        fig.savefig(os.path.join(out, f"heatmap_{safe(metric)}.png"), dpi=dpi)
        plt.close(fig)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("sweep_dir")
    parser.add_argument("--metrics", help="comma-separated metric names (results.csv without m.)")
    parser.add_argument("--out", help="output folder (default SWEEP_DIR/figures)")
    parser.add_argument("--dpi", type=int, default=80)
    args = parser.parse_args()
    rows = read_csv(os.path.join(args.sweep_dir, "results.csv"))
    summary = read_csv(os.path.join(args.sweep_dir, "summary.csv"))
    design, kinds, base = read_spec(os.path.join(args.sweep_dir, "sweep.spec"))
    if not rows:
        sys.exit("no runs in results.csv")
    params = [c[2:] for c in rows[0] if c.startswith("p.")]
    if args.metrics:
        metrics = args.metrics.split(",")
    else:
        ranked = sorted((r for r in summary if r["rank"] == "1" and number(r["effect"])),
                        key=lambda r: -number(r["effect"]) if design == "lhs" else r["metric"])
        metrics = list(dict.fromkeys(r["metric"] for r in ranked))[:4]
    out = args.out or os.path.join(args.sweep_dir, "figures")
    os.makedirs(out, exist_ok=True)
    metric_vs_parameter(rows, params, kinds, design, base_values(rows, params, base), metrics,
                        out, args.dpi)
    tornado(summary, metrics, out, args.dpi)
    if design == "grid" and len(params) == 2:
        heatmap(rows, params, metrics, out, args.dpi)
    print(f"wrote figures for {', '.join(metrics)} to {out}")


if __name__ == "__main__":
    main()
