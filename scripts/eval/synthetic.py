#!/usr/bin/python3
"""Runs the paper's synthetic study (Ding et al., ICCV 2021, Sec. 4.1, Fig. 3) and reports it.

Drives the C++ tool eval/synthetic_study (built beforehand: this script builds nothing) once per
experiment: noise (lambda = 0, image noise 0-2 px), gravity_noise (roll and pitch noise 0-0.5 deg at
2 px) and distortion (lambda = -0.4, image noise 0-2 px). Writes into --out:
  <experiment>_stats.csv   per level, solver and error: problems, failures, median and quartiles;
  zero_distortion.png      box plots like Fig. 3a (focal and rotation errors);
  distortion.png           box plots like Fig. 3b (focal, distortion and rotation errors);
  summary.md               tables of medians and the gravity solvers against their baselines.
The per-problem CSVs of the tool go to --raw (default <build>/synthetic_raw), as they are large.
Exits 1 when the tool fails or an output is missing. Needs numpy and matplotlib (Debian's python3).
"""
import argparse
import csv
import math
import os
import subprocess
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.patches  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
EXPERIMENTS = ["noise", "gravity_noise", "distortion"]
METRICS = [("focal_error", "relative focal error"), ("rotation_error_deg", "rotation error [deg]"),
           ("lambda_error", "distortion error |λ_e - λ_g|")]
UNDISTORTED = ["h1_gravity", "h2", "h1f_gravity", "h2f12_gravity", "h2f", "h3f12", "h4"]
DISTORTED = ["h1l_gravity", "h2lf_gravity", "h3l12f12_gravity", "h3lf", "h5l", "h6l12"]
GRAVITY = {"h1_gravity", "h1f_gravity", "h2f12_gravity", "h1l_gravity", "h2lf_gravity",
           "h3l12f12_gravity"}
# The paper's colours where it has them (H1(G) red, H1f(G) green, H1λ(G) blue, H2λf(G) magenta).
COLOURS = {"h1_gravity": "tab:red", "h1f_gravity": "tab:green", "h1l_gravity": "tab:blue",
           "h2lf_gravity": "m", "h2f12_gravity": "yellowgreen", "h3l12f12_gravity": "orchid",
           "h2": "black", "h2f": "tab:orange", "h3f12": "tab:brown", "h4": "tab:gray",
           "h3lf": "tab:purple", "h5l": "tab:cyan", "h6l12": "tab:olive"}
# Like-for-like comparisons: (gravity solver, baseline, metrics).
PAIRS = [("h1_gravity", "h2", ["rotation_error_deg"]),
         ("h1f_gravity", "h2f", ["focal_error", "rotation_error_deg"]),
         ("h1f_gravity", "h4", ["focal_error", "rotation_error_deg"]),
         ("h2f12_gravity", "h3f12", ["focal_error", "rotation_error_deg"]),
         ("h1l_gravity", "h3lf", ["lambda_error", "rotation_error_deg"]),
         ("h1l_gravity", "h5l", ["lambda_error", "rotation_error_deg"]),
         ("h2lf_gravity", "h3lf", ["focal_error", "lambda_error", "rotation_error_deg"]),
         ("h2lf_gravity", "h5l", ["focal_error", "lambda_error", "rotation_error_deg"]),
         ("h3l12f12_gravity", "h6l12", ["focal_error", "lambda_error", "rotation_error_deg"])]


def missing_note(results):
    """Says so when the paper's H3λf baseline is absent (it came late to solvers/)."""
    distorted = [e for e in results if e != "noise"]
    if not distorted or any("h3lf" in results[e][0] for e in distorted):
        return ""
    return "H3λf (Byrod et al., in the paper's Fig. 3b) was not in the tool's output: not shown."


def level_of(experiment, row):
    return float(row["gravity_noise_deg" if experiment == "gravity_noise" else "image_noise_px"])


def level_name(experiment):
    return "roll/pitch noise [deg] at 2 px" if experiment == "gravity_noise" else "image noise [px]"


def run_tool(tool, experiment, problems, seed, path):
    command = [tool, "--experiment", experiment, "--problems", str(problems), "--seed", str(seed),
               "--out", path]
    result = subprocess.run(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if result.returncode != 0:
        sys.exit(f"synthetic.py: {' '.join(command)} failed ({result.returncode}): "
                 f"{result.stderr.strip()}")


def load(path, experiment):
    """{solver: {level: {metric: np.array of the solved problems}}}, labels, failures."""
    data, labels, failed, total = {}, {}, {}, {}
    with open(path, newline="", encoding="utf-8") as f:
        for row in csv.DictReader(f):
            solver, level = row["solver"], level_of(experiment, row)
            labels[solver] = row["label"]
            per_level = data.setdefault(solver, {}).setdefault(level, {m: [] for m, _ in METRICS})
            total[solver, level] = total.get((solver, level), 0) + 1
            if row["ok"] != "1":
                failed[solver, level] = failed.get((solver, level), 0) + 1
                continue
            for metric, _ in METRICS:
                if row[metric] != "":
                    per_level[metric].append(float(row[metric]))
    for solver in data:
        for level in data[solver]:
            for metric in data[solver][level]:
                data[solver][level][metric] = np.array(data[solver][level][metric])
    return data, labels, failed, total


def write_stats(path, experiment, data, labels, failed, total):
    with open(path, "w", newline="", encoding="utf-8") as f:
        out = csv.writer(f)
        out.writerow(["experiment", level_name(experiment).split(" [")[0].replace(" ", "_")
                      .replace("/", "_"), "solver", "label", "metric", "problems", "failed",
                      "median", "q25", "q75"])
        for solver in data:
            for level in sorted(data[solver]):
                for metric, _ in METRICS:
                    values = data[solver][level][metric]
                    if values.size == 0:
                        continue
                    q25, median, q75 = np.percentile(values, [25, 50, 75])
                    out.writerow([experiment, level, solver, labels[solver], metric,
                                  total[solver, level], failed.get((solver, level), 0),
                                  f"{median:.4g}", f"{q25:.4g}", f"{q75:.4g}"])


def box_panel(ax, experiment, data, solvers, metric, title):
    """Grouped box plots (whiskers at 1.5 IQR, no fliers) on a log axis. A noise-free level's
    errors (near machine precision) would squash the rest, so that level gets a note instead."""
    solvers = [s for s in solvers if s in data and any(
        data[s][level][metric].size for level in data[s])]
    if not solvers:
        ax.set_visible(False)
        return
    levels = sorted(next(iter(data.values())).keys())
    exact_level = experiment != "gravity_noise" and levels[0] == 0
    width = 0.8 / len(solvers)
    low, high, exact_max = math.inf, 0.0, 0.0
    for i, solver in enumerate(solvers):
        for j, level in enumerate(levels):
            values = data[solver][level][metric]
            if values.size == 0:
                continue
            if exact_level and j == 0:
                exact_max = max(exact_max, float(np.median(values)))
                continue
            boxes = ax.boxplot([values], positions=[j + (i - (len(solvers) - 1) / 2) * width],
                               widths=width * 0.85, showfliers=False, patch_artist=True,
                               manage_ticks=False)
            boxes["boxes"][0].set_facecolor(COLOURS[solver])
            boxes["boxes"][0].set_alpha(0.8)
            boxes["medians"][0].set_color("black")
            # The axis spans the boxes and upper whiskers; lower whiskers of near-zero errors
            # would stretch a log axis over decades of nothing.
            high = max(high, max(w.get_ydata().max() for w in boxes["whiskers"]))
            q25 = np.percentile(values, 25)
            if q25 > 0:
                low = min(low, q25)
    ax.set_yscale("log")
    if high > 0 and low < math.inf:
        ax.set_ylim(low / 4, high * 1.5)
    if exact_level:
        ax.text(0, 0.5, f"noise-free:\nall medians\n≤ {exact_max:.0e}", ha="center", va="center",
                transform=ax.get_xaxis_transform(), fontsize=8)
    ax.set_xticks(range(len(levels)))
    ax.set_xticklabels([f"{level:g}" for level in levels])
    ax.set_xlim(-0.5, len(levels) - 0.5)
    ax.set_xlabel(level_name(experiment))
    ax.set_title(title, fontsize=10)
    ax.grid(axis="y", which="major", alpha=0.3)


def plot(path, results, rows, solvers, columns, suptitle, note=None):
    """One row per experiment of rows that was run, one column per (metric, solvers); one legend
    of every solver shown, below the panels."""
    rows = [e for e in rows if e in results]
    if not rows:
        return False
    fig, axes = plt.subplots(len(rows), len(columns), figsize=(5.2 * len(columns), 3.8 * len(rows)),
                             squeeze=False)
    names = dict(METRICS)
    shown, labels = [], {}
    for r, experiment in enumerate(rows):
        data = results[experiment][0]
        labels.update(results[experiment][1])
        for c, (metric, panel_solvers) in enumerate(columns):
            chosen = [s for s in solvers if s in panel_solvers]
            box_panel(axes[r][c], experiment, data, chosen, metric, names[metric])
            shown += [s for s in chosen if s in data and s not in shown]
    handles = [matplotlib.patches.Patch(color=COLOURS[s], alpha=0.8, label=labels[s])
               for s in solvers if s in shown]
    fig.legend(handles=handles, loc="lower center", ncol=len(handles), fontsize=9, frameon=False)
    fig.suptitle(suptitle + (f"\n{note}" if note else ""), fontsize=11)
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return True


def fmt(metric, value):
    if value is None or math.isnan(value):
        return "-"
    if metric == "focal_error":
        return f"{100 * value:.3g}%"
    return f"{value:.3g}"


def median(data, solver, level, metric):
    values = data.get(solver, {}).get(level, {}).get(metric)
    return float(np.median(values)) if values is not None and values.size else float("nan")


def summary(path, results, problems, seed):
    lines = ["# Synthetic study (paper Sec. 4.1, Fig. 3)", "",
             f"{problems} problems per level, seed {seed}, regenerate with "
             "`/usr/bin/python3 scripts/eval/synthetic.py` (after building `synthetic_study`). "
             "Set-up of tests/support/synthetic.h: 200 points in [-3,3]x[-3,3]x[4,6], f = 1000 px, "
             "1600x1200 images, roll and pitch up to 30 deg, relative yaw up to 45 deg; minimal "
             "samples; the solution closest to the truth (least max of rotation error in degrees, "
             "focal and λ errors) is scored; failures (no usable solution) "
             "are left out of the medians and counted separately. Focal error is relative "
             "(the worse camera for two-focal solvers), rotation error the angle of R_e R_g^T in "
             "degrees, distortion error |λ_e - λ_g| (CONVENTIONS scale, S = 800 px; the worse "
             "camera for two-λ solvers). Homography solvers (H4, H5λ, H6λ12) get their focal(s) "
             "from H (Brown et al.'s extraction) and then the rotation. Roll/pitch noise: "
             "Gaussian of the given sigma on both roll and pitch of both cameras. " +
             missing_note(results),
             ""]
    titles = {"noise": "(a) λ = 0, image noise", "gravity_noise":
              "(b) roll and pitch noise at 2 px image noise (distortion solvers at λ = -0.4)",
              "distortion": "(c) λ = -0.4, image noise"}
    for experiment in EXPERIMENTS:
        if experiment not in results:
            continue
        data, labels, failed, total = results[experiment]
        levels = sorted(next(iter(data.values())).keys())
        lines += [f"## {titles[experiment]}", ""]
        for metric, name in METRICS:
            solvers = [s for s in data if any(data[s][lv][metric].size for lv in levels)]
            if not solvers:
                continue
            lines += [f"Median {name} vs {level_name(experiment)}:", "",
                      "| solver | " + " | ".join(f"{lv:g}" for lv in levels) + " |",
                      "|---|" + "---:|" * len(levels)]
            for s in solvers:
                cells = [fmt(metric, median(data, s, lv, metric)) for lv in levels]
                lines.append(f"| {labels[s]} | " + " | ".join(cells) + " |")
            lines.append("")
        failures = [(s, lv) for s in data for lv in levels if failed.get((s, lv), 0)]
        if failures:
            lines += ["Failures (no usable solution), % of problems:", "",
                      "| solver | " + " | ".join(f"{lv:g}" for lv in levels) + " |",
                      "|---|" + "---:|" * len(levels)]
            for s in sorted({s for s, _ in failures}, key=list(data).index):
                lines.append(f"| {labels[s]} | " + " | ".join(
                    f"{100 * failed.get((s, lv), 0) / total[s, lv]:.1f}" for lv in levels) + " |")
            lines.append("")
        verdicts = []
        for gravity, baseline, metrics in PAIRS:
            if gravity not in data or baseline not in data:
                continue
            for metric in metrics:
                noisy = [lv for lv in levels if lv > 0 or experiment == "gravity_noise"]
                ours = [median(data, gravity, lv, metric) for lv in noisy]
                theirs = [median(data, baseline, lv, metric) for lv in noisy]
                wins = sum(a <= b for a, b in zip(ours, theirs))
                verdicts.append(f"| {labels[gravity]} vs {labels[baseline]} | {metric} | "
                                f"{wins}/{len(noisy)} | {fmt(metric, ours[-1])} vs "
                                f"{fmt(metric, theirs[-1])} |")
        if verdicts:
            lines += ["Gravity solver vs its baseline: levels (noisy ones) where the gravity "
                      "solver's median is at most the baseline's, and the medians at the largest "
                      "level:", "", "| pair | error | levels won | medians at the largest |",
                      "|---|---|---:|---|"] + verdicts + [""]
    with open(path, "w", encoding="utf-8") as f:
        f.write("\n".join(lines))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--build", default="build-release",
                        help="build directory holding eval/synthetic_study (relative: to the repo)")
    parser.add_argument("--out", default="results/synthetic",
                        help="output directory (relative: to the repo)")
    parser.add_argument("--raw", default=None,
                        help="directory of the per-problem CSVs (default <build>/synthetic_raw)")
    parser.add_argument("--problems", type=int, default=1000, help="problems per noise level")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--experiments", nargs="+", choices=EXPERIMENTS, default=EXPERIMENTS)
    args = parser.parse_args()
    if args.problems < 1:
        sys.exit("synthetic.py: --problems must be at least 1")

    build = os.path.join(REPO, args.build)
    out = os.path.join(REPO, args.out)
    raw = os.path.join(REPO, args.raw) if args.raw else os.path.join(build, "synthetic_raw")
    tool = os.path.join(build, "eval", "synthetic_study")
    if not os.access(tool, os.X_OK):
        sys.exit(f"synthetic.py: {tool} not found: build the synthetic_study target first")
    os.makedirs(out, exist_ok=True)
    os.makedirs(raw, exist_ok=True)

    results, expected = {}, []
    for experiment in args.experiments:
        path = os.path.join(raw, f"{experiment}.csv")
        run_tool(tool, experiment, args.problems, args.seed, path)
        results[experiment] = load(path, experiment)
        stats = os.path.join(out, f"{experiment}_stats.csv")
        write_stats(stats, experiment, *results[experiment])
        expected.append(stats)

    # Fig. 3a: focal error of the focal-unknown solvers, rotation error of all (lambda = 0).
    focal_solvers = ["h1f_gravity", "h2f12_gravity", "h2f", "h3f12", "h4"]
    figure = os.path.join(out, "zero_distortion.png")
    if plot(figure, results, ["noise", "gravity_noise"], UNDISTORTED,
            [("focal_error", focal_solvers), ("rotation_error_deg", UNDISTORTED)],
            "λ = 0 (Fig. 3a): top image noise, bottom roll/pitch noise at 2 px"):
        expected.append(figure)
    figure = os.path.join(out, "distortion.png")
    if plot(figure, results, ["distortion", "gravity_noise"], DISTORTED,
            [("focal_error", DISTORTED), ("lambda_error", DISTORTED),
             ("rotation_error_deg", DISTORTED)],
            "λ = -0.4 (Fig. 3b): top image noise, bottom roll/pitch noise at 2 px",
            missing_note(results)):
        expected.append(figure)
    path = os.path.join(out, "summary.md")
    summary(path, results, args.problems, args.seed)
    expected.append(path)

    missing = [p for p in expected if not os.path.isfile(p) or os.path.getsize(p) == 0]
    if missing:
        sys.exit("synthetic.py: missing outputs: " + ", ".join(missing))
    print("synthetic.py: wrote " + ", ".join(os.path.relpath(p, REPO) for p in expected))


if __name__ == "__main__":
    main()
