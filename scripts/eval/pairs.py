#!/usr/bin/python3
"""The seed paper's real-data experiment (Sec. 4.2): Table 2 and the CDFs of Fig. 4.

Runs the C++ driver pairs_table (eval/pairs_table.cc) on views cut out of the panoramas in
../shared/data/equirect, undistorted and with lambda -0.2 and -0.4, then writes
OUT/table2.md (the paper's layout, its own figures beside ours) and OUT/cdf_*.png.
Exits 1 when H1f(G) on the undistorted pairs misses sane bounds (median reprojection error
< 1 px, median focal error < 1 %, failures < 20 %), 2 on bad arguments.

  /usr/bin/python3 scripts/eval/pairs.py --quick   # a few pairs, under 2 minutes (ctest)
  /usr/bin/python3 scripts/eval/pairs.py --full    # every panorama, --max-pairs per condition

Run from the project root. Needs numpy and matplotlib (Debian's python3, not pyenv's).
"""

import argparse
import csv
import math
import os
import subprocess
import sys
import time

import matplotlib
import matplotlib.ticker

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

LAMBDAS = [0.0, -0.2, -0.4]

QUICK = {
    "panoramas": ["pannellum_examplepano.jpg", "vrview_walrus.jpg"],
    "max_pairs": {0.0: 12, -0.2: 6, -0.4: 6},
}
FULL = {"panoramas": [], "max_pairs": {0.0: 0, -0.2: 0, -0.4: 0}}  # 0: all pairs.

# Minimal solver function -> the paper's name.
PAPER_NAME = {
    "h1_gravity": "H1(G)",
    "h1f_gravity": "H1f(G)",
    "h1l_gravity": "H1λ(G)",
    "h2lf_gravity": "H2λf(G)",
    "h2f12_gravity": "H2f12(G)",
    "h3l12f12_gravity": "H3λ12f12(G)",
    "h2": "H2",
    "h2f": "H2f",
    "h3f12": "H3f12",
    "h4": "H4",
    "h5l": "H5λ",
    "h3lf": "H3λf",
    "h6l12": "H6λ12",
}

# The paper's Table 2: (undistorted eps_r px, eps_f %, t ms, distorted eps_r, eps_f, t).
PAPER = {
    "H1(G)": (0.7, None, 9.1, 3.0, None, 19.3),
    "H1λ(G)": (0.7, None, 11.6, 2.6, None, 12.2),
    "H2": (0.7, None, 10.9, 3.5, None, 25.1),
    "H4": (0.7, None, 13.0, 2.9, None, 26.5),
    "H5λ": (0.7, None, 104.1, 3.7, None, 186.1),
    "H1f(G)": (0.7, 0.1, 7.8, 2.4, 2.9, 16.5),
    "H2f": (0.7, 0.1, 12.4, 3.1, 2.6, 25.9),
    "H2λf(G)": (0.7, 0.3, 15.0, 3.8, 1.7, 22.3),
    "H3λf": (0.6, 0.4, 46.6, 1.1, 1.0, 59.1),
}

# The sampling model of a row (minimal_camera, or camera when none), in the paper's order.
KNOWN_FOCAL = ["calibrated", "distortion"]
UNKNOWN_FOCAL = ["focal", "focal+distortion", "varying-focal", "varying"]

# The sane bounds of the check, H1f(G) on undistorted pairs.
BOUND_ERROR_PX = 1.0
BOUND_FOCAL = 0.01
BOUND_FAILURES = 0.20


def condition_name(lam):
    return "undistorted" if lam == 0 else "lambda %g" % lam


def condition_file(lam):
    return "undistorted" if lam == 0 else "lambda%g" % lam


def run_driver(args, lam, panoramas, max_pairs, csv_path):
    driver = os.path.join(args.build, "eval", "pairs_table")
    if not os.access(driver, os.X_OK):
        sys.exit("pairs.py: no driver %s (build the pairs_table target)" % driver)
    command = [
        driver,
        "--lambda", "%g" % lam,
        "--step-deg", "10",
        "--gravity-noise-deg", "0.06",
        "--keypoints", "8000",
        "--threshold", "3",
        "--confidence", "0.99",
        "--max-pairs", str(max_pairs),
        "--threads", str(args.threads),
        "--seed", str(args.seed),
        "--out", csv_path,
    ]
    if panoramas:
        command += ["--panoramas"] + panoramas
    print("pairs.py: " + " ".join(command), flush=True)
    start = time.time()
    done = subprocess.run(command, stderr=subprocess.PIPE, text=True)
    lines = done.stderr.strip().splitlines()
    for line in lines[-3:]:
        print("  " + line, flush=True)
    if done.returncode == 2:
        sys.exit("pairs.py: the driver rejected its options")
    if done.returncode != 0:
        print("pairs.py: the driver reported problems (exit %d):\n%s"
              % (done.returncode, "\n".join(l for l in lines if "pairs," not in l)), flush=True)
        if not os.path.exists(csv_path):
            sys.exit(1)
    return time.time() - start


def number(text):
    return float(text) if text != "" else math.nan


def load_rows(csv_path):
    with open(csv_path, newline="") as f:
        return list(csv.DictReader(f))


class Row:
    """One solver under one condition: per pair statistics, failures as infinite errors."""

    def __init__(self, rows):
        first = rows[0]
        self.solver = first["solver"]
        self.camera = first["camera"]
        self.minimal = first["minimal_camera"]
        self.gravity = first["gravity"] == "1"
        self.pairs = len(rows)
        ok = np.array([r["success"] == "1" for r in rows])
        self.failures = float(np.mean(~ok))
        self.cpu_ms = np.array([number(r["time_cpu_ms"]) for r in rows])
        self.wall_ms = np.array([number(r["time_wall_ms"]) for r in rows])
        self.error_px = np.where(ok, [number(r["median_error_px"]) for r in rows], np.inf)
        self.focal_rel = np.where(ok, [number(r["focal_error"]) for r in rows], np.inf)
        self.unknown_focal = self.camera in UNKNOWN_FOCAL

    def name(self):
        return PAPER_NAME.get(self.solver, self.solver)


def group(rows):
    """Rows of one condition by (gravity, sampling model, minimal solver): H2 and H4 share a model."""
    groups = {}
    for r in rows:
        key = (r["gravity"] == "1", r["minimal_camera"] or r["camera"], r["solver"])
        groups.setdefault(key, []).append(r)
    return {key: Row(value) for key, value in groups.items()}


def ordered_keys(keys, models):
    """The keys of these sampling models: gravity first, then by model, then the paper's order."""
    solvers = list(PAPER_NAME)

    def order(key):
        gravity, model, solver = key
        rank = solvers.index(solver) if solver in solvers else len(solvers)
        return (not gravity, models.index(model), rank, solver)

    return sorted({k for k in keys if k[1] in models}, key=order)


def median(values):
    return float(np.median(values)) if len(values) else math.nan


def fmt(value, digits=2):
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    if math.isinf(value):
        return "∞"
    return "%.*f" % (digits, value)


def label(row, names_seen):
    """The paper's name, with the sampling model when two rows share a solver."""
    name = row.name()
    if names_seen.get(name, 0) > 1:
        name += " [%s]" % (row.minimal or row.camera)
    if row.minimal:
        name += " + λ LS"
    return name


def write_table(path, conditions, meta):
    lines = []
    out = lines.append
    out("# Paper Table 2 on our panoramas (issue 8)")
    out("")
    out("Generated by `scripts/eval/pairs.py %s` from eval/pairs_table.cc. %s" % (meta["mode"], meta["text"]))
    out("")
    out("Per pair, EstimatePairGeometry (GC-RANSAC-style loop, threshold 3 px, confidence 0.99) "
        "with each minimal solver; gravity solvers get the sidecar gravity (0.06° RMS noise), "
        "baselines (non-gravity path) none. Under distortion the solvers without λ sample with "
        "their own model and λ is fitted by the least squares (\"+ λ LS\"), as the paper's "
        "H6λ polish does. "
        "H4 (the 4-point homography, beside H2 on the same known-focal pairs) is scored as the "
        "rotation nearest to each sample's homography at the known focal, since our pair model is "
        "a rotation; under distortion few samples then keep a consensus, hence its iterations. "
        "t: thread CPU time of the estimate alone [ms], average and median over pairs. "
        "ε_r: median over pairs of the median transfer error of the ground-truth inliers [px]. "
        "ε_f: median over pairs of the relative focal error [%] (unknown-focal models). "
        "Failure: no model, or the ground-truth inliers' mean error above 3 px; failed pairs "
        "count as infinite errors in the medians and CDFs. "
        "[Brackets]: the paper's Table 2 (SUN360, 579,800 pairs; its distorted column for both "
        "our λ; its t is an average on other hardware).")
    out("")
    header = "| solver |"
    rule = "|---|"
    for lam in conditions:
        n = condition_name(lam)
        header += " %s ε_r [px] | ε_f [%%] | t avg [ms] | t med [ms] | fail |" % n
        rule += "---:|---:|---:|---:|---:|"
    for title, models in (("Known focal length", KNOWN_FOCAL), ("Unknown focal length", UNKNOWN_FOCAL)):
        out("**%s**" % title)
        out("")
        out(header)
        out(rule)
        all_keys = [k for rows in conditions.values() for k in rows]
        for key in ordered_keys(all_keys, models):
            present = [conditions[lam].get(key) for lam in conditions]
            if not any(present):
                continue
            first = next(r for r in present if r)
            names = {}
            for r in conditions[next(iter(conditions))].values():
                names[r.name()] = names.get(r.name(), 0) + 1
            line = "| %s |" % label(first, names).replace(" + λ LS", "")
            for lam, row in zip(conditions, present):
                if row is None:
                    line += " | | | | |"
                    continue
                paper = PAPER.get(row.name())
                offset = 0 if lam == 0 else 3
                err = fmt(median(row.error_px))
                foc = fmt(100 * median(row.focal_rel)) if row.unknown_focal else "-"
                tav = fmt(float(np.mean(row.cpu_ms)))
                if paper:
                    err += " [%s]" % fmt(paper[offset], 1)
                    if row.unknown_focal and paper[offset + 1] is not None:
                        foc += " [%s]" % fmt(paper[offset + 1], 1)
                    tav += " [%s]" % fmt(paper[offset + 2], 1)
                line += " %s | %s | %s | %s | %.0f %% |" % (
                    err, foc, tav, fmt(median(row.cpu_ms)), 100 * row.failures)
            out(line)
        shown = {PAPER_NAME.get(r.solver, r.solver) for rows in conditions.values()
                 for key, r in rows.items() if key[1] in models}
        missing = [n for n in PAPER if n not in shown and
                   (PAPER[n][1] is None) == (title == "Known focal length")]
        if missing:
            out("")
            out("Paper rows without a counterpart here: " + "; ".join(
                "%s: undistorted %s px, %s %%, %s ms, distorted %s px, %s %%, %s ms"
                % ((n,) + tuple(fmt(v, 1) for v in PAPER[n])) for n in missing) + ".")
        out("")

    out("## Per condition")
    for lam, rows in conditions.items():
        out("")
        out("### %s" % condition_name(lam))
        out("")
        out("| solver | gravity | camera (sampling) | pairs | t avg [ms] | t med [ms] | wall med [ms] "
            "| ε_r [px] | ε_r p90 [px] | ε_f [%] | fail |")
        out("|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|")
        names = {}
        for r in rows.values():
            names[r.name()] = names.get(r.name(), 0) + 1
        for key in ordered_keys(rows, KNOWN_FOCAL + UNKNOWN_FOCAL):
            row = rows[key]
            out("| %s | %s | %s%s | %d | %s | %s | %s | %s | %s | %s | %.0f %% |" % (
                label(row, names), "yes" if row.gravity else "no", row.camera,
                " (%s)" % row.minimal if row.minimal else "", row.pairs,
                fmt(float(np.mean(row.cpu_ms))), fmt(median(row.cpu_ms)), fmt(median(row.wall_ms)),
                fmt(median(row.error_px)), fmt(float(np.percentile(row.error_px, 90, method="higher"))),
                fmt(100 * median(row.focal_rel)) if row.unknown_focal else "-",
                100 * row.failures))
    out("")
    with open(path, "w") as f:
        f.write("\n".join(lines))


def plot_cdfs(path, lam, rows):
    """Fig. 4: CDFs of time, reprojection error and focal error, one curve per solver."""
    fig, axes = plt.subplots(1, 3, figsize=(16, 4.8))
    names = {}
    for r in rows.values():
        names[r.name()] = names.get(r.name(), 0) + 1
    colours = plt.get_cmap("tab10")
    models = KNOWN_FOCAL + UNKNOWN_FOCAL
    baselines = set()  # Sampling models whose first baseline is drawn.
    for key in ordered_keys(rows, models):
        row = rows[key]
        # One colour per sampling model: a gravity solver and its baseline side by side, a second
        # baseline of the model (H4 beside H2) dotted.
        if row.gravity:
            linestyle = "-"
        else:
            linestyle = ":" if key[1] in baselines else "--"
            baselines.add(key[1])
        style = dict(color=colours(models.index(key[1])), linestyle=linestyle,
                     linewidth=1.8 if row.gravity else 1.3, label=label(row, names))
        for axis, values, scale in ((axes[0], row.cpu_ms / 1e3, 1), (axes[1], row.error_px, 1),
                                    (axes[2], row.focal_rel, 100)):
            if axis is axes[2] and not row.unknown_focal:
                continue
            # Failures (infinite errors) never arrive: the curve tops out at the success rate.
            v = np.sort(values[np.isfinite(values)] * scale)
            y = np.arange(1, len(v) + 1) / len(values)
            axis.step(np.concatenate(([v[0] if len(v) else 0], v)), np.concatenate(([0], y)),
                      where="post", **style)
    axes[0].set_xscale("log")
    axes[0].set_xlabel("processing time [s] (thread CPU)")
    axes[1].set_xscale("log")
    axes[1].set_xlabel("median reprojection error of ground-truth inliers [px]")
    axes[2].set_xscale("log")
    axes[2].set_xlabel("relative focal length error [%]")
    for axis in axes:
        axis.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())  # Narrow ranges clutter.
        axis.set_ylim(0, 1.02)
        axis.set_ylabel("probability")
        axis.grid(alpha=0.3)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="center right", fontsize=8, frameon=False)
    fig.suptitle("%s pairs (%d per solver); solid: gravity solvers, dashed: baselines, "
                 "dotted: H4 beside H2"
                 % (condition_name(lam), max(r.pairs for r in rows.values())))
    fig.tight_layout(rect=(0, 0, 0.86, 1))
    fig.savefig(path, dpi=110)
    plt.close(fig)


def check(conditions):
    """The sane bounds on H1f(G), undistorted; returns the problems."""
    rows = conditions.get(0.0)
    row = rows.get((True, "focal", "h1f_gravity")) if rows else None
    if row is None:
        return ["no H1f(G) rows on undistorted pairs"]
    problems = []
    err, foc = median(row.error_px), median(row.focal_rel)
    if not err < BOUND_ERROR_PX:
        problems.append("median reprojection error %.3f px >= %g px" % (err, BOUND_ERROR_PX))
    if not foc < BOUND_FOCAL:
        problems.append("median focal error %.3f %% >= %g %%" % (100 * foc, 100 * BOUND_FOCAL))
    if not row.failures < BOUND_FAILURES:
        problems.append("failure rate %.0f %% >= %.0f %%" % (100 * row.failures, 100 * BOUND_FAILURES))
    print("pairs.py: H1f(G) undistorted: %d pairs, median error %.3f px, focal %.3f %%, "
          "failures %.0f %%" % (row.pairs, err, 100 * foc, 100 * row.failures))
    return problems


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--build", default="build-release", help="CMake build directory")
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--quick", action="store_true", help="two panoramas, a few pairs")
    mode.add_argument("--full", action="store_true", help="every panorama (default)")
    parser.add_argument("--out", default="results/pairs", help="output directory")
    parser.add_argument("--max-pairs", type=int, help="pairs per condition (overrides the mode)")
    parser.add_argument("--threads", type=int, default=2, help="driver workers")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--no-run", action="store_true", help="re-render from existing CSVs")
    args = parser.parse_args()
    if args.max_pairs is not None and args.max_pairs < 1:
        parser.error("--max-pairs must be positive")
    settings = QUICK if args.quick else FULL
    os.makedirs(args.out, exist_ok=True)

    start = time.time()
    conditions = {}
    seconds = {}
    for lam in LAMBDAS:
        csv_path = os.path.join(args.out, "pairs_%s.csv" % condition_file(lam))
        max_pairs = args.max_pairs or settings["max_pairs"][lam]
        if not args.no_run:
            seconds[lam] = run_driver(args, lam, settings["panoramas"], max_pairs, csv_path)
        rows = load_rows(csv_path)
        if not rows:
            sys.exit("pairs.py: no usable pairs in %s" % csv_path)
        conditions[lam] = group(rows)
        plot_cdfs(os.path.join(args.out, "cdf_%s.png" % condition_file(lam)), lam, conditions[lam])

    pairs = {lam: max(r.pairs for r in rows.values()) for lam, rows in conditions.items()}
    panoramas = sorted({r["panorama"] for r in load_rows(
        os.path.join(args.out, "pairs_%s.csv" % condition_file(0.0)))})
    text = ("Pairs per condition: %s, from %d panoramas (%s): 80° views every 10° of yaw "
            "(pitch ±10°, roll ±5°), a seeded random subset of the overlapping pairs "
            "(same views in every condition), pairs with fewer than 10 ground-truth inliers "
            "skipped; 8000 SIFT keypoints, mutual NN + ratio 0.8. %s"
            % (", ".join("%s %d" % (condition_name(l), n) for l, n in pairs.items()),
               len(panoramas), ", ".join(panoramas),
               "Driver time: %s." % ", ".join("%.0f s" % s for s in seconds.values())
               if seconds else ""))
    write_table(os.path.join(args.out, "table2.md"), conditions,
                {"mode": "--quick" if args.quick else "--full", "text": text})
    print("pairs.py: wrote %s/table2.md and cdf_*.png in %.0f s" % (args.out, time.time() - start))
    problems = check(conditions)
    for p in problems:
        print("pairs.py: H1f(G) undistorted out of bounds: " + p, file=sys.stderr)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
