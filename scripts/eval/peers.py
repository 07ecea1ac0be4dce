#!/usr/bin/env python3
"""End-to-end comparison of plumb with OpenCV's cv::Stitcher and Hugin's command line.

Every tool runs on the same folders: synthetic sets cut by `plumb synth` out of the equirectangular
panoramas in ../shared/data/equirect (exact ground truth) and the real sequences in
../shared/data/sequences (no ground truth). Each tool is scored from its own cameras, all turned
into one model per image (pixel <-> world ray):
  plumb     report.json (division model, CONVENTIONS.md);
  OpenCV    eval/opencv_stitch's JSON of cv::Stitcher::cameras() (pinhole, focal, ppx, ppy);
  Hugin     the optimised .pto: y/p/r with R_world_from_camera = Ry(y) Rx(p) Rz(r)
            (lib/report/pto.cc), v, a/b/c, d/e; the model is checked against pano_trafo over
            every image and the script exits if they differ by more than TRAFO_TOLERANCE_PX.
Scores (synthetic sets): images registered (in the largest panorama / component), images placed
correctly (orientation within PLACED_DEG of the truth after the best common rotation), pixel
transfer error between ground-truth overlapping pairs (a pixel of image a through the estimated
cameras into image b, against the true pixel; median and 95th percentile), level error (angle
between estimated and true world 'down' in each camera, as scripts/score_report.py), focal error,
wall time and peak memory (/usr/bin/time). Real sequences: images registered, RMS inlier
transfer error of the control points the tool exports (plumb's and Hugin's .pto), time, memory.
Writes OUT/peers.md and OUT/peers_contact.png; WORK/peers.json holds the numbers.
"""
import argparse
import functools
import io
import itertools
import json
import math
import os
import pickle
import re
import resource
import shutil
import signal
import subprocess
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
from score_report import angle_deg  # noqa: E402  (the project's rotation-angle helper)

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
DATA = os.path.normpath(os.path.join(ROOT, "..", "shared", "data"))
MEMORY_LIMIT_BYTES = 10 << 30  # Address space per tool step: a runaway peer fails, not the machine.
PLACED_DEG = 1.0  # An image is placed correctly when its orientation error is below this [deg].
HUGIN_TOOLS = ["pto_gen", "cpfind", "cpclean", "autooptimiser", "pano_modify", "nona", "enblend",
               "pano_trafo"]
TOOLS = ["plumb", "opencv", "opencv-sift", "hugin"]


# ---------------------------------------------------------------------------------------------
# Rotations and camera models. Every model maps pixels (N x 2, (0, 0) = centre of the top-left
# pixel) to unit world rays and world rays back to pixels, both with a validity mask (a lens model
# need not cover the whole image).

def rot_x(deg):
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def rot_y(deg):
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def rot_z(deg):
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


class Camera:
    """R_world_from_camera plus the intrinsics of one of three lens models."""

    def __init__(self, width, height, R, focal_px):
        self.width, self.height, self.R, self.focal_px = width, height, np.asarray(R), focal_px

    def rays(self, pixels):
        x, ok = self.rays_in_camera(np.asarray(pixels, float))
        rays = x @ self.R.T
        return rays / np.linalg.norm(rays, axis=1, keepdims=True), ok

    def project(self, world_rays):
        x = world_rays @ self.R  # Camera-frame rays (R^T x for each row).
        pixels, ok = self.pixels_from_camera_rays(x)
        ok &= (pixels[:, 0] >= -0.5) & (pixels[:, 0] <= self.width - 0.5)
        ok &= (pixels[:, 1] >= -0.5) & (pixels[:, 1] <= self.height - 0.5)
        return pixels, ok


class DivisionCamera(Camera):
    """CONVENTIONS.md: q = (p - c) / S, q_u = q / (1 + lambda |q|^2), ray = (q_u S / f, 1)."""

    def __init__(self, width, height, R, focal_px, principal_point, lam, scale_px):
        super().__init__(width, height, R, focal_px)
        self.c, self.lam, self.S = np.asarray(principal_point, float), lam, scale_px

    def rays_in_camera(self, pixels):
        q = (pixels - self.c) / self.S
        denom = 1.0 + self.lam * np.sum(q * q, axis=1, keepdims=True)
        ok = denom[:, 0] > 1e-9
        qu = q / np.where(ok[:, None], denom, 1.0)
        return np.hstack([qu * self.S / self.focal_px, np.ones((len(q), 1))]), ok

    def pixels_from_camera_rays(self, x):
        z = np.where(x[:, 2] > 1e-9, x[:, 2], 1.0)
        qu = x[:, :2] / z[:, None] * self.focal_px / self.S
        ru = np.linalg.norm(qu, axis=1)
        # r / (1 + lambda r^2) = ru: the root that tends to ru as lambda -> 0.
        disc = 1.0 - 4.0 * self.lam * ru * ru
        ok = (x[:, 2] > 1e-9) & (disc >= 0)
        denom = 2.0 * self.lam * ru
        small = np.abs(denom) < 1e-12
        r = np.where(small, ru, (1.0 - np.sqrt(np.maximum(disc, 0))) / np.where(small, 1, denom))
        scale = np.where(ru > 1e-12, r / np.maximum(ru, 1e-12), 1.0)
        return self.c + qu * scale[:, None] * self.S, ok


class PinholeCamera(Camera):
    """OpenCV's CameraParams: K = [[f, 0, ppx], [0, f * aspect, ppy], [0, 0, 1]]."""

    def __init__(self, width, height, R, focal_px, aspect, principal_point):
        super().__init__(width, height, R, focal_px)
        self.aspect, self.c = aspect, np.asarray(principal_point, float)

    def rays_in_camera(self, pixels):
        d = pixels - self.c
        return np.column_stack([d[:, 0] / self.focal_px, d[:, 1] / (self.focal_px * self.aspect),
                                np.ones(len(d))]), np.ones(len(d), bool)

    def pixels_from_camera_rays(self, x):
        ok = x[:, 2] > 1e-9
        z = np.where(ok, x[:, 2], 1.0)
        f = np.array([self.focal_px, self.focal_px * self.aspect])
        return self.c + x[:, :2] / z[:, None] * f, ok


class HuginCamera(Camera):
    """PanoTools (lib/report/pto.cc): ideal = f' (X/Z, Y/Z), f' = w / (2 tan(v/2)); source =
    ideal (a t^3 + b t^2 + c t + d), t = |ideal| / (min(w, h) / 2), d = 1 - a - b - c; plus the
    shift (d, e) and the centre ((w-1)/2, (h-1)/2). The focal at the centre is f' d.
    As libpano13 (SetCorrectionRadius), the polynomial only holds up to its first turning point
    t_max (the smallest positive root of d/dt of t (a t^3 + b t^2 + c t + d)): ideal radii beyond
    it map nowhere, and source pixels farther out than its value there have no ray at all. A
    strongly barrel-distorted lens fitted with b < 0 hits this inside the image corners."""

    def __init__(self, width, height, yaw, pitch, roll, hfov_deg, a, b, c, shift):
        self.fprime = width / (2.0 * math.tan(math.radians(hfov_deg) / 2.0))
        self.poly = (a, b, c, 1.0 - a - b - c)
        super().__init__(width, height, rot_y(yaw) @ rot_x(pitch) @ rot_z(roll),
                         self.fprime * self.poly[3])
        self.norm = min(width, height) / 2.0
        self.centre = np.array([(width - 1) / 2.0 + shift[0], (height - 1) / 2.0 + shift[1]])
        roots = np.roots([4 * a, 3 * b, 2 * c, self.poly[3]]) if any((a, b, c)) else []
        turning = [z.real for z in roots if abs(z.imag) < 1e-12 and z.real > 0]
        self.t_max = min(turning) if turning else math.inf
        self.source_t_max = self._source_t(self.t_max) if turning else math.inf

    def _source_t(self, t):
        """Normalised source radius of the normalised ideal radius t."""
        a, b, c, d = self.poly
        return (((a * t + b) * t + c) * t + d) * t

    def rays_in_camera(self, pixels):
        src = pixels - self.centre
        ts = np.linalg.norm(src, axis=1) / self.norm
        ok = ts < self.source_t_max
        # Bisection on the monotone interval [0, t_max] (the source radius increases with the ideal
        # one there), then Newton to polish: robust up to the edge of the lens's domain.
        lo = np.zeros_like(ts)
        hi = np.full_like(ts, self.t_max if math.isfinite(self.t_max) else 0.0)
        if not math.isfinite(self.t_max):  # Monotone everywhere: grow the bracket.
            hi = np.maximum(ts, 1.0)
            while np.any(self._source_t(hi) < ts):
                hi = np.where(self._source_t(hi) < ts, 2 * hi, hi)
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            below = self._source_t(mid) < ts
            lo, hi = np.where(below, mid, lo), np.where(below, hi, mid)
        ti = 0.5 * (lo + hi)
        a, b, c, d = self.poly
        for _ in range(3):
            slope = ((4 * a * ti + 3 * b) * ti + 2 * c) * ti + d
            ti = ti - (self._source_t(ti) - ts) / np.where(np.abs(slope) > 1e-12, slope, 1e-12)
        scale = np.where(ts > 1e-12, ti / np.maximum(ts, 1e-12), 1.0 / d)
        ideal = src * scale[:, None]
        return np.column_stack([ideal / self.fprime, np.ones(len(ideal))]), ok

    def pixels_from_camera_rays(self, x):
        ok = x[:, 2] > 1e-9
        z = np.where(ok, x[:, 2], 1.0)
        ideal = x[:, :2] / z[:, None] * self.fprime
        t = np.linalg.norm(ideal, axis=1) / self.norm
        a, b, c, d = self.poly
        factor = ((a * t + b) * t + c) * t + d
        return self.centre + ideal * factor[:, None], ok & (t < self.t_max) & (factor > 0)


def division_camera(entry, top):
    width = entry.get("width", top.get("width"))
    height = entry.get("height", top.get("height"))
    dist = entry.get("distortion", top.get("distortion", {})) or {}
    pp = entry.get("principal_point", [(width - 1) / 2.0, (height - 1) / 2.0])
    return DivisionCamera(width, height, entry["R_world_from_camera"],
                          entry.get("focal_px", top.get("focal_px")), pp,
                          dist.get("lambda", 0.0), dist.get("scale_px", max(width, height) / 2.0))


# ---------------------------------------------------------------------------------------------
# Reading each tool's cameras: {file name: Camera} for the registered images.

def plumb_cameras(report_path):
    report = json.load(open(report_path))
    if not report.get("panoramas"):
        return {}, None
    largest = max(report["panoramas"], key=lambda p: len(p["images"]))
    cams = {os.path.basename(i["file"]): division_camera(i, {}) for i in largest["images"]}
    return cams, largest.get("bundle", {}).get("final_rms_px")


def opencv_cameras(json_path):
    data = json.load(open(json_path))
    return {c["file"]: PinholeCamera(c["width"], c["height"], c["R_world_from_camera"],
                                     c["focal_px"], c["aspect"], c["principal_point"])
            for c in data["cameras"]}


def parse_pto(path):
    """Image lines ({variable: value or ('=', index)}, file) and control points of a .pto."""
    images, points = [], []
    for line in open(path):
        if line.startswith("i "):
            name = re.search(r'n"([^"]*)"', line).group(1)
            values = {}
            for token in re.sub(r'n"[^"]*"', "", line).split()[1:]:
                m = re.match(r"([A-Za-z]+)(=?)(.*)$", token)
                key, link, value = m.groups()
                values[key] = ("=", int(value)) if link else float(value)
            images.append((values, name))
        elif line.startswith("c "):
            v = dict((t[0], float(t[1:])) for t in line.split()[1:] if t[0] in "nNxyXY")
            points.append((int(v["n"]), int(v["N"]), v["x"], v["y"], v["X"], v["Y"]))
    return images, points


def hugin_cameras(pto_path):
    """Every image of the optimised project, by file name, in project order."""
    images, points = parse_pto(pto_path)

    def value(i, key):
        v = images[i][0].get(key, 0.0)
        return value(v[1], key) if isinstance(v, tuple) else v

    cams = {}
    for i, (values, name) in enumerate(images):
        cams[os.path.basename(name)] = HuginCamera(
            int(values["w"]), int(values["h"]), value(i, "y"), value(i, "p"), value(i, "r"),
            value(i, "v"), value(i, "a"), value(i, "b"), value(i, "c"),
            (value(i, "d"), value(i, "e")))
    return cams, [os.path.basename(name) for _, name in images], points


def largest_component(n, edges):
    parent = list(range(n))

    def find(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for a, b in edges:
        parent[find(a)] = find(b)
    groups = {}
    for i in range(n):
        groups.setdefault(find(i), []).append(i)
    return max(groups.values(), key=len) if n else []


TRAFO_TOLERANCE_PX = 0.01  # HuginCamera must agree with pano_trafo this well [image px].


def pano_trafo_check(pto_path, cams, names, work):
    """Compares HuginCamera with Hugin's own transform (pano_trafo) on a 360x180 equirectangular
    canvas, for a grid over the whole of every image (edges and corners included): where our model
    gives a ray, pano_trafo's image -> canvas and canvas -> image must agree with it; where it gives
    none (outside the lens polynomial's domain), pano_trafo's image -> canvas -> image must not
    return to the pixel either (its inverse has no solution there); and rays just beyond the
    polynomial's turning point must map nowhere in both. Returns (largest disagreement
    [image px], pixels checked, pixels without a ray, problems); a problem is a sentence."""
    W, H = 3600, 1800
    D = W / (2 * math.pi)  # Canvas pixels per radian.
    check = os.path.join(work, "trafo_check.pto")
    with open(check, "w") as f:
        for ln in open(pto_path):
            f.write(f"p f2 w{W} h{H} v360 E0 R0\n" if ln.startswith("p ") else ln)

    def trafo(k, points, reverse):
        cmd = ["pano_trafo"] + (["-r"] if reverse else []) + [check, str(k)]
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=60, check=True,
                             input="".join(f"{x:.9f} {y:.9f}\n" for x, y in points))
        got = np.array([[float(t) for t in ln.split()] for ln in out.stdout.strip().splitlines()])
        if got.shape != (len(points), 2):
            raise ValueError(f"pano_trafo {' '.join(cmd[1:])}: {len(got)} lines for {len(points)}")
        return got

    worst, checked, outside, problems = 0.0, 0, 0, []
    for k, name in enumerate(names):
        cam = cams[name]
        gx, gy = np.meshgrid(np.linspace(0, cam.width - 1, 17), np.linspace(0, cam.height - 1, 13))
        pixels = np.column_stack([gx.ravel(), gy.ravel()])
        r, ok = cam.rays(pixels)
        ours = np.column_stack([(W - 1) / 2.0 + D * np.arctan2(r[:, 0], r[:, 2]),
                                (H - 1) / 2.0 + D * np.arcsin(np.clip(r[:, 1], -1, 1))])
        to_px = cam.focal_px / D  # Canvas distance near the image centre -> image pixels.
        got = trafo(k, pixels, False)
        d = np.abs(got - ours)
        d[:, 0] = np.minimum(d[:, 0], W - d[:, 0])  # Longitude wraps.
        forward = np.linalg.norm(d, axis=1) * to_px
        back = trafo(k, np.where(ok[:, None], ours, got), True)
        back_err = np.linalg.norm(back - pixels, axis=1)
        ours_back, seen = cam.project(r)
        self_err = np.where(seen, np.linalg.norm(ours_back - pixels, axis=1), math.inf)
        err = np.maximum(np.maximum(forward, back_err), self_err)
        worst = max(worst, float(np.max(err[ok]))) if ok.any() else worst
        checked += len(pixels)
        outside += int(np.sum(~ok))
        for i in np.flatnonzero(ok & (err > TRAFO_TOLERANCE_PX))[:3]:
            problems.append(f"{name} pixel ({pixels[i][0]:.1f}, {pixels[i][1]:.1f}): our model and "
                            f"pano_trafo differ by {err[i]:.4f} px (forward {forward[i]:.4f}, "
                            f"pano_trafo -r {back_err[i]:.4f}, own round trip {self_err[i]:.4f})")
        for i in np.flatnonzero(~ok & (back_err < 1.0))[:3]:
            problems.append(f"{name} pixel ({pixels[i][0]:.1f}, {pixels[i][1]:.1f}): our model "
                            "gives no ray but pano_trafo maps it and back")
        if math.isfinite(cam.t_max):  # Beyond the turning point: nowhere for either.
            angle = np.linspace(0, 2 * math.pi, 8, endpoint=False)
            t = cam.t_max * np.array([1.01, 1.2])[:, None] * np.ones_like(angle)
            ideal = cam.norm * np.column_stack([(t * np.cos(angle)).ravel(),
                                                (t * np.sin(angle)).ravel()])
            rays = np.column_stack([ideal / cam.fprime, np.ones(len(ideal))]) @ cam.R.T
            rays /= np.linalg.norm(rays, axis=1, keepdims=True)
            _, seen = cam.project(rays)
            canvas = np.column_stack([(W - 1) / 2.0 + D * np.arctan2(rays[:, 0], rays[:, 2]),
                                      (H - 1) / 2.0 + D * np.arcsin(np.clip(rays[:, 1], -1, 1))])
            hugin = trafo(k, canvas, True)
            inside = ((hugin[:, 0] >= -0.5) & (hugin[:, 0] <= cam.width - 0.5) &
                      (hugin[:, 1] >= -0.5) & (hugin[:, 1] <= cam.height - 0.5))
            if np.any(seen | inside):
                problems.append(f"{name}: rays beyond the lens's turning point t = {cam.t_max:.3f} "
                                f"reach the image (ours {int(seen.sum())}, pano_trafo "
                                f"{int(inside.sum())} of {len(seen)})")
    return worst, checked, outside, problems


# ---------------------------------------------------------------------------------------------
# Scoring.

def grid(cam, nx=16, ny=12):
    gx, gy = np.meshgrid(np.linspace(0, cam.width - 1, nx), np.linspace(0, cam.height - 1, ny))
    return np.column_stack([gx.ravel(), gy.ravel()])


def truth_pairs(truth, min_fraction=0.05):
    """Ordered pairs (a, b) of true cameras that overlap: for each, grid pixels of a, their true
    pixels in b."""
    pairs = []
    for a, b in itertools.permutations(sorted(truth), 2):
        pa = grid(truth[a])
        rays, ok = truth[a].rays(pa)
        pb, seen = truth[b].project(rays)
        ok &= seen
        if ok.mean() >= min_fraction:
            pairs.append((a, b, pa[ok], pb[ok]))
    return pairs


def best_alignment(est, truth, names):
    """The rotation G (world_true from world_est) with the most images within PLACED_DEG, refined
    as the chordal mean over them; returns the orientation errors [deg] per image."""
    best = None
    for n in names:
        G = truth[n].R @ est[n].R.T
        inliers = [m for m in names if angle_deg(G @ est[m].R @ truth[m].R.T) < PLACED_DEG]
        if best is None or len(inliers) > len(best):
            best = inliers
    if not best:
        best = names
    U, _, Vt = np.linalg.svd(sum(truth[m].R @ est[m].R.T for m in best))
    G = U @ np.diag([1, 1, np.linalg.det(U @ Vt)]) @ Vt
    return {m: angle_deg(G @ est[m].R @ truth[m].R.T) for m in names}


def score_synthetic(est, truth, pairs):
    names = sorted(set(est) & set(truth))
    s = {"registered": len(names), "total": len(truth)}
    if len(names) < 2:
        return s
    orientation = best_alignment(est, truth, names)
    s["placed"] = sum(e < PLACED_DEG for e in orientation.values())
    errors = []
    for a, b, pa, pb_true in pairs:
        if a in est and b in est:
            rays, ok = est[a].rays(pa)
            pb, seen = est[b].project(rays)
            ok &= seen
            e = np.linalg.norm(pb - pb_true, axis=1)
            errors.append(np.where(ok, e, max(truth[b].width, truth[b].height)))  # Lost = 1 image.
    errors = np.concatenate(errors) if errors else np.array([np.nan])
    s["transfer_median_px"] = float(np.median(errors))
    s["transfer_p95_px"] = float(np.percentile(errors, 95))
    down = np.array([0.0, 1.0, 0.0])
    level = [math.degrees(math.acos(np.clip(np.dot(est[n].R.T @ down, truth[n].R.T @ down),
                                            -1, 1))) for n in names]
    s["level_median_deg"], s["level_max_deg"] = float(np.median(level)), float(np.max(level))
    focal = [abs(est[n].focal_px / truth[n].focal_px - 1) * 100 for n in names]
    s["focal_median_pct"] = float(np.median(focal))
    return s


def control_point_rms(cams, names, points):
    """RMS [px] of the symmetric transfer error of control points (image indices into names)."""
    sq = []
    for ia, ib, x, y, X, Y in points:
        a, b = names[ia], names[ib]
        if a not in cams or b not in cams:
            continue
        for (s, ps), (t, pt) in (((a, (x, y)), (b, (X, Y))), ((b, (X, Y)), (a, (x, y)))):
            rays, ok = cams[s].rays(np.array([ps]))
            p, seen = cams[t].project(rays)
            if ok[0] and seen[0]:
                sq.append(float(np.sum((p[0] - np.array(pt)) ** 2)))
    return math.sqrt(np.mean(sq)) if sq else None


# ---------------------------------------------------------------------------------------------
# Running the tools.

def limit_memory():
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT_BYTES, MEMORY_LIMIT_BYTES))


@functools.lru_cache(maxsize=None)
def sanitized(program):
    """Whether program was built with AddressSanitizer (the sanitizer build's plumb and
    opencv_stitch): it reserves terabytes of address space for its shadow memory, so an address
    space limit stops it at start; its own RSS limit bounds it instead."""
    try:
        with open(shutil.which(program) or program, "rb") as f:
            return b"__asan_init" in f.read()
    except OSError:
        return False


def timed(cmd, log, timeout, cwd=None):
    """Runs cmd under /usr/bin/time; returns (exit code, wall s, CPU s, peak RSS MB)."""
    tfile = log + ".time"
    env, limit = None, limit_memory
    if sanitized(cmd[0]):
        env = dict(os.environ)
        env["ASAN_OPTIONS"] = (env.get("ASAN_OPTIONS", "") +
                               ":hard_rss_limit_mb=%d" % (MEMORY_LIMIT_BYTES >> 20))
        limit = None
    start = time.monotonic()
    with open(log, "a") as out:
        out.write("$ " + " ".join(cmd) + "\n")
        out.flush()
        # A session of its own, so that a timeout stops the tool and not only /usr/bin/time
        # (killing time alone leaves the tool running through the next steps).
        proc = subprocess.Popen(["/usr/bin/time", "-f", "%e %U %S %M", "-o", tfile] + cmd,
                                stdout=out, stderr=subprocess.STDOUT, cwd=cwd, env=env,
                                preexec_fn=limit, start_new_session=True)
        try:
            rc = proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
            return "timeout", time.monotonic() - start, None, None
    try:
        wall, user, system, rss_kb = open(tfile).read().split()[-4:]
        return rc, float(wall), float(user) + float(system), float(rss_kb) / 1024.0
    except (OSError, ValueError):
        return rc, time.monotonic() - start, None, None


class Run:
    """One tool on one set: status, cameras, outputs, time and memory summed over its steps."""

    def __init__(self, tool):
        self.tool, self.status, self.cams, self.wall, self.peak_mb = tool, "ok", {}, 0.0, 0.0
        self.cpu = 0.0
        self.pano, self.rms_px, self.note = None, None, ""

    def step(self, cmd, log, timeout, cwd=None):
        rc, wall, cpu, mb = timed(cmd, log, timeout, cwd)
        self.wall += wall
        self.cpu += cpu or 0.0
        self.peak_mb = max(self.peak_mb, mb or 0.0)
        if rc != 0 and self.status == "ok":
            self.status = f"{os.path.basename(cmd[0])} {'timed out' if rc == 'timeout' else f'exit {rc}'}"
            # OpenCV's allocator names the request it refused (within the memory limit).
            refused = re.findall(r"Insufficient memory\) Failed to allocate (\d+) bytes",
                                 open(log, errors="replace").read())
            if refused:
                self.status += f" (out of memory: asked for {int(refused[-1]) / 1e9:.1f} GB)"
        return rc == 0

    def usage_figures(self):
        """CPU seconds and peak MB, both None when a stopped step took its figures with it."""
        if "timed out" in self.status:
            return None, None
        return self.cpu, self.peak_mb


def images_of(folder):
    ext = (".jpg", ".jpeg", ".png", ".tif", ".tiff")
    return sorted(f for f in os.listdir(folder) if f.lower().endswith(ext))


def run_plumb(args, folder, out):
    r = Run("plumb")
    log = os.path.join(out, "log.txt")
    report, pano, pto = (os.path.join(out, n) for n in ("report.json", "pano.jpg", "p.pto"))
    r.step([os.path.join(args.build, "app", "plumb"), "stitch", folder, "-o", pano, "--report",
            report, "--pto", pto, "--force", "--quiet"], log, args.timeout)
    r.pano = pano if os.path.exists(pano) else None
    return r


def read_plumb(r, out):
    report, pto = os.path.join(out, "report.json"), os.path.join(out, "p.pto")
    if os.path.exists(report):
        r.cams, bundle_rms = plumb_cameras(report)
        r.note = f"bundle RMS {bundle_rms:.2f} px" if bundle_rms is not None else ""
        if os.path.exists(pto):
            _, names, points = hugin_cameras(pto)
            r.rms_px = control_point_rms(r.cams, names, points)


def run_opencv(args, folder, out, sift):
    r = Run("opencv-sift" if sift else "opencv")
    log = os.path.join(out, "log.txt")
    cams, pano = os.path.join(out, "cameras.json"), os.path.join(out, "pano.jpg")
    r.step([os.path.join(args.build, "eval", "opencv_stitch"), folder, "-o", pano, "--json", cams,
            "--force"] + (["--sift"] if sift else []), log, args.timeout)
    r.pano = pano if os.path.exists(pano) else None
    return r


def read_opencv(r, out):
    cams = os.path.join(out, "cameras.json")
    if os.path.exists(cams):
        r.cams = opencv_cameras(cams)
        status = json.load(open(cams))["status"]
        if status != "ok":
            r.status = status


def run_hugin(args, folder, out, fov_deg=None):
    """fov_deg: the horizontal field of view pto_gen starts from, as a real photo's EXIF focal would
    give it; None: pto_gen's own (EXIF, else 50 degrees)."""
    r = Run("hugin")
    log = os.path.join(out, "log.txt")
    files = [os.path.join(folder, f) for f in images_of(folder)]
    p = lambda name: os.path.join(out, name)  # noqa: E731
    fov = [f"--fov={fov_deg:g}"] if fov_deg else []
    steps = [["pto_gen", "-o", p("0_gen.pto")] + fov + files,
             ["cpfind", "--multirow", "-o", p("1_cp.pto"), p("0_gen.pto")],
             ["cpclean", "-o", p("2_clean.pto"), p("1_cp.pto")],
             ["autooptimiser", "-a", "-m", "-l", "-s", "-o", p("3_opt.pto"), p("2_clean.pto")],
             ["pano_modify", "--fov=AUTO", "--canvas=AUTO", "--crop=AUTO", "-o", p("4_final.pto"),
              p("3_opt.pto")],
             ["nona", "-m", "TIFF_m", "-o", p("remap_"), p("4_final.pto")]]
    for cmd in steps:
        if not r.step(cmd, log, args.timeout):
            break
    if r.status == "ok":
        remapped = sorted(p(f) for f in os.listdir(out) if f.startswith("remap_"))
        if r.step(["enblend", "-o", p("pano.tif")] + remapped, log, args.timeout):
            r.pano = p("pano.tif")
        for f in remapped:
            os.remove(f)
    return r


def read_hugin(r, out):
    """Cameras from the optimised project; exits if HuginCamera disagrees with pano_trafo (the
    scores would be wrong) or the check cannot run."""
    pto = os.path.join(out, "3_opt.pto")
    r.trafo_check = None
    if not os.path.exists(pto):
        return
    cams, names, points = hugin_cameras(pto)
    # Registered: the largest group of images joined by control points (autooptimiser leaves
    # the others where pto_gen put them).
    keep = largest_component(len(names), [(a, b) for a, b, *_ in points])
    r.cams = {names[i]: cams[names[i]] for i in keep} if points else {}
    r.rms_px = control_point_rms(r.cams, names, points)
    try:
        worst, checked, outside, problems = pano_trafo_check(pto, cams, names, out)
    except (subprocess.SubprocessError, ValueError, OSError) as e:
        sys.exit(f"peers: {pto}: pano_trafo check of the Hugin camera model failed: {e}")
    if problems:
        sys.exit(f"peers: {pto}: the Hugin camera model disagrees with pano_trafo (tolerance "
                 f"{TRAFO_TOLERANCE_PX} px), scores would be wrong:\n  " + "\n  ".join(problems))
    r.trafo_check = (worst, checked, outside)


# ---------------------------------------------------------------------------------------------
# Sets.

def synthetic_sets(quick):
    def s(pano, views, step, fov, lam, size):
        name = f"{os.path.splitext(pano)[0]}_{views}v" + (f"_l{lam:g}" if lam else "")
        return {"name": name, "pano": pano, "views": views, "step": step, "fov": fov,
                "lambda": lam, "size": size}
    if quick:
        return [s("pannellum_examplepano.jpg", 12, 30, 80, 0.0, "480x360")]
    # Every combination of source and distortion, first with 12 views of 80 degrees every 30,
    # then with 36 views of 60 degrees every 10 (three-fold overlap, smaller images).
    panos = ("pannellum_examplepano.jpg", "panolens_building.jpg")
    return [s(pano, views, step, fov, lam, size)
            for views, step, fov, size in ((12, 30, 80, "640x480"), (36, 10, 60, "480x360"))
            for pano in panos for lam in (0.0, -0.15)]


def make_set(args, spec):
    folder = os.path.join(args.work, "sets", spec["name"])
    if os.path.exists(os.path.join(folder, "ground_truth.json")):
        return folder
    cmd = [os.path.join(args.build, "app", "plumb"), "synth",
           os.path.join(DATA, "equirect", spec["pano"]), folder, "--views", str(spec["views"]),
           "--step-deg", str(spec["step"]), "--fov-deg", str(spec["fov"]), "--size", spec["size"],
           "--lambda", str(spec["lambda"]), "--pitch-deg", "10", "--roll-deg", "5", "--seed", "1",
           "--force"]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    return folder


def real_sets():
    root = os.path.join(DATA, "sequences")
    out = []
    for dirpath, _, files in sorted(os.walk(root)):
        if len(images_of(dirpath)) >= 2:
            out.append({"name": os.path.relpath(dirpath, root).split(os.sep)[-1], "folder": dirpath})
    return out


# ---------------------------------------------------------------------------------------------
# Output.

def fmt(v, spec):
    return "–" if v is None or (isinstance(v, float) and math.isnan(v)) else format(v, spec)


def usage(r):
    """Wall, CPU and memory cells of a run."""
    cpu, mb = r.usage_figures()
    return f"{r.wall:.1f} | {fmt(cpu, '.1f')} | {fmt(mb, '.0f')}"


def write_markdown(path, synthetic, real, quick, notes, timeout_s):
    lines = ["# plumb against OpenCV and Hugin, end to end", "",
             "Generated by `scripts/eval/run.sh " + ("--quick" if quick else "--full") +
             "` (scripts/eval/peers.py). Every tool is scored from its own cameras in the same "
             "way; see the script's docstring for the definitions. Placed: orientation within "
             f"{PLACED_DEG:g} deg after the best common rotation. Transfer: a grid pixel of "
             "image a taken through the estimated cameras into an overlapping image b, against "
             "its true pixel (pixels that leave image b, or for which the tool's lens model has "
             "no ray, count as one image size). Level: angle between estimated and true 'down' "
             "per camera. Focal: at the image centre. Time and "
             "memory: wall clock, CPU time (user + system, all threads) and peak RSS of the "
             "tool's processes (Hugin: summed / max over its 7 steps), on a 2-core machine that "
             "other work may share: CPU time is the steadier of the two. A tool step still running "
             f"after {timeout_s:g} s is stopped and the tool scored as failed; each step may use "
             f"{MEMORY_LIMIT_BYTES >> 30} GB of address space.", "",
             "## Synthetic sets (plumb synth, ground truth)", "",
             "| set | tool | status | registered | placed | transfer median px | transfer p95 px "
             "| level median / max deg | focal err % | wall s | CPU s | peak MB |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for name, runs in synthetic:
        for r in runs:
            s = r.score
            lines.append(
                f"| {name} | {r.tool} | {r.status} | {s.get('registered', 0)}/{s['total']} | "
                f"{s.get('placed', 0)}/{s['total']} | {fmt(s.get('transfer_median_px'), '.2f')} | "
                f"{fmt(s.get('transfer_p95_px'), '.2f')} | "
                f"{fmt(s.get('level_median_deg'), '.3f')} / {fmt(s.get('level_max_deg'), '.3f')} | "
                f"{fmt(s.get('focal_median_pct'), '.2f')} | {usage(r)} |")
    if real:
        lines += ["", "## Real sequences (no ground truth)", "",
                  "RMS: symmetric transfer error of the control points the tool exports (plumb's "
                  "and Hugin's .pto) through its own cameras; cv::Stitcher exports none.", "",
                  "| sequence | tool | status | registered | inlier RMS px | wall s | CPU s | peak MB |",
                  "|---|---|---|---|---|---|---|---|"]
        for name, total, runs in real:
            for r in runs:
                lines.append(f"| {name} | {r.tool} | {r.status} | {len(r.cams)}/{total} | "
                             f"{fmt(r.rms_px, '.2f')} | {usage(r)} |")
    lines += ["", "Hugin starts from the true field of view on the synthetic sets (`pto_gen --fov`), "
              "standing in for the EXIF focal length real photos carry and the synthetic views "
              "lack; without it pto_gen assumes 50 degrees, which `autooptimiser -a` may keep. "
              "plumb and cv::Stitcher get no focal."]
    if notes:
        lines += ["", "## Notes", ""] + [f"- {n}" for n in notes]
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")


def thumbnail(path, width=480):
    from PIL import Image
    Image.MAX_IMAGE_PIXELS = None
    try:
        im = Image.open(path)
        im.thumbnail((width, width))
        if im.mode in ("RGBA", "LA"):  # enblend's alpha: composite over grey.
            bg = Image.new("RGB", im.size, (128, 128, 128))
            bg.paste(im.convert("RGBA"), mask=im.convert("RGBA").split()[-1])
            im = bg
        return np.asarray(im.convert("RGB"))
    except (OSError, ValueError):
        return None


def contact_sheet(path, rows):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(len(rows), len(TOOLS), figsize=(4.2 * len(TOOLS), 1.6 * len(rows)),
                             squeeze=False)
    for i, (name, runs) in enumerate(rows):
        for j, tool in enumerate(TOOLS):
            ax = axes[i][j]
            ax.set_xticks([])
            ax.set_yticks([])
            r = next((r for r in runs if r.tool == tool), None)
            img = thumbnail(r.pano) if r is not None and r.pano else None
            if img is not None:
                ax.imshow(img)
            else:
                ax.text(0.5, 0.5, "no panorama" if r is None else r.status, ha="center",
                        va="center", fontsize=7, transform=ax.transAxes)
            if i == 0:
                ax.set_title(tool, fontsize=9)
            if j == 0:
                ax.set_ylabel(name, fontsize=6, rotation=0, ha="right", va="center")
    fig.tight_layout()
    # A 256-colour palette keeps the sheet (photographs, mostly) a few hundred KB as PNG.
    from PIL import Image
    buffer = io.BytesIO()
    fig.savefig(buffer, dpi=80, format="png")
    plt.close(fig)
    buffer.seek(0)
    sheet = Image.open(buffer).convert("RGB").quantize(colors=256, method=Image.MEDIANCUT,
                                                       dither=Image.NONE)
    sheet.save(path, optimize=True)


# ---------------------------------------------------------------------------------------------

def check_quick(synthetic):
    """--quick's assertions: every tool ran and produced cameras, plumb's scores are sane."""
    problems = []
    for name, runs in synthetic:
        for r in runs:
            if r.status != "ok" or len(r.cams) < 2:
                problems.append(f"{name}: {r.tool} did not run ({r.status}, {len(r.cams)} cameras)")
            if r.tool == "plumb":
                s = r.score
                if s.get("registered") != s["total"] or s.get("placed") != s["total"]:
                    problems.append(f"{name}: plumb placed {s.get('placed')} of {s['total']}")
                for key, limit in (("transfer_median_px", 2.0), ("transfer_p95_px", 6.0),
                                   ("level_max_deg", 0.5), ("focal_median_pct", 3.0)):
                    if not s.get(key, math.inf) <= limit:
                        problems.append(f"{name}: plumb {key} {s.get(key)} above {limit}")
    return problems


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--build", required=True, help="build folder with app/plumb, eval/")
    parser.add_argument("--work", required=True, help="scratch folder (sets, tool outputs)")
    parser.add_argument("--out", required=True, help="folder for peers.md, peers_contact.png")
    parser.add_argument("--quick", action="store_true", help="one small set, assertions")
    parser.add_argument("--only", choices=["synthetic", "real"], help="one kind of set only")
    parser.add_argument("--timeout", type=float, default=600, help="per tool step [s]")
    parser.add_argument("--resume", action="store_true", help="reuse finished runs in WORK")
    args = parser.parse_args()
    missing = [t for t in HUGIN_TOOLS if shutil.which(t) is None]
    if missing:
        sys.exit(f"peers: Hugin tools missing ({', '.join(missing)}): run scripts/setup.sh")
    os.makedirs(args.work, exist_ok=True)
    os.makedirs(args.out, exist_ok=True)

    synthetic, real, sheet = [], [], []
    for spec in synthetic_sets(args.quick) if args.only != "real" else []:
        folder = make_set(args, spec)
        truth_json = json.load(open(os.path.join(folder, "ground_truth.json")))
        truth = {os.path.basename(i["file"]): division_camera(i, truth_json)
                 for i in truth_json["images"]}
        pairs = truth_pairs(truth)
        runs = []
        for tool in TOOLS:
            r = run_tool(args, tool, spec["name"], folder, spec["fov"])
            r.score = score_synthetic(r.cams, truth, pairs)
            print(f"peers:   {r.status}, {r.wall:.1f} s, {json.dumps(r.score)}", flush=True)
            runs.append(r)
        synthetic.append((spec["name"], runs))
        sheet.append((spec["name"], runs))
        write_outputs(args, synthetic, real, sheet)
    if not args.quick and args.only != "synthetic":
        for seq in real_sets():
            runs = []
            for tool in TOOLS:
                r = run_tool(args, tool, "real_" + seq["name"], seq["folder"], None)
                print(f"peers:   {r.status}, {len(r.cams)} registered, {r.wall:.1f} s, "
                      f"RMS {r.rms_px}", flush=True)
                runs.append(r)
            real.append((seq["name"], len(images_of(seq["folder"])), runs))
            sheet.append((seq["name"], runs))
            write_outputs(args, synthetic, real, sheet)
    if args.quick:
        problems = check_quick(synthetic)
        if problems:
            sys.exit("peers --quick FAILED:\n  " + "\n  ".join(problems))
        print("peers --quick: all tools ran, plumb within bounds")


def run_tool(args, tool, set_name, folder, fov_deg):
    """One tool on one folder in WORK/runs/SET/TOOL; with --resume a finished run is reused."""
    out = os.path.join(args.work, "runs", set_name, tool)
    saved = os.path.join(out, "run.pickle")
    if args.resume and os.path.exists(saved):
        r = pickle.load(open(saved, "rb"))
    else:
        shutil.rmtree(out, ignore_errors=True)
        os.makedirs(out)
        print(f"peers: {set_name}: {tool} ...", flush=True)
        r = (run_plumb(args, folder, out) if tool == "plumb" else
             run_hugin(args, folder, out, fov_deg) if tool == "hugin" else
             run_opencv(args, folder, out, tool == "opencv-sift"))
        pickle.dump(r, open(saved, "wb"))
    # Cameras are always read afresh from the tool's files, so a resumed run is scored by the
    # current models, never by pickled ones.
    r.cams, r.rms_px, r.note = {}, None, ""
    (read_plumb if tool == "plumb" else read_hugin if tool == "hugin" else read_opencv)(r, out)
    return r


def write_outputs(args, synthetic, real, sheet):
    """The markdown table, the contact sheet and WORK/peers.json of the sets done so far."""
    notes = []
    for name, runs in synthetic:
        for r in runs:
            if getattr(r, "trafo_check", None) is not None:
                worst, checked, outside = r.trafo_check
                notes.append(f"{name}: Hugin camera model vs pano_trafo: max {worst:.4f} px over "
                             f"{checked} pixels of all images" +
                             (f"; {outside} of them ({100.0 * outside / checked:.1f} %, corners) "
                              "lie beyond Hugin's fitted lens polynomial's turning point, have no "
                              "ray in Hugin either and count as lost" if outside else ""))
    for name, runs in synthetic:
        for r in runs:
            if r.note:
                notes.append(f"{name}: {r.tool}: {r.note}")
    for name, _, runs in real:
        for r in runs:
            if r.note:
                notes.append(f"{name}: {r.tool}: {r.note}")
    write_markdown(os.path.join(args.out, "peers.md"), synthetic, real, args.quick, notes,
                   args.timeout)
    contact_sheet(os.path.join(args.out, "peers_contact.png"), sheet)
    def usage_json(r):
        cpu, mb = r.usage_figures()
        return {"wall_s": r.wall, "cpu_s": cpu, "peak_mb": mb}

    json.dump({"synthetic": [{"set": n, "runs": [{"tool": r.tool, "status": r.status,
                                                  **usage_json(r), **r.score} for r in runs]}
                             for n, runs in synthetic],
               "real": [{"set": n, "images": t, "runs": [{"tool": r.tool, "status": r.status,
                                                          "registered": len(r.cams),
                                                          "rms_px": r.rms_px, **usage_json(r)}
                                                         for r in runs]}
                        for n, t, runs in real]},
              open(os.path.join(args.work, "peers.json"), "w"), indent=1)
    print(f"peers: wrote {os.path.join(args.out, 'peers.md')}", flush=True)


if __name__ == "__main__":
    main()
