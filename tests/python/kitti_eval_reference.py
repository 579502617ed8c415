#!/usr/bin/python3
"""Independent reference for nb_eval: the KITTI odometry metrics re-implemented in numpy from the
devkit's evaluate_odometry.cpp and kitti-odom-eval's published algorithm (segment errors, ATE, RPE,
alignment), run against nb_eval's JSON on perturbed real KITTI ground truth.

Usage: kitti_eval_reference.py --nb-eval PATH --gt-dir DIR --work DIR
"""
import argparse
import json
import os
import subprocess
import sys

import numpy as np

LENGTHS = [100, 200, 300, 400, 500, 600, 700, 800]


def load(path):
    rows = np.loadtxt(path, ndmin=2)
    poses = {}
    for k, r in enumerate(rows):
        idx, vals = (int(r[0]), r[1:]) if r.size == 13 else (k, r)
        T = np.eye(4)
        T[:3, :] = vals.reshape(3, 4)
        poses[idx] = T
    return poses


def save(path, poses):
    with open(path, "w") as f:
        for k in sorted(poses):
            f.write(" ".join("%.9e" % v for v in poses[k][:3, :].reshape(-1)) + "\n")


def rot_err(E):
    return np.arccos(max(min(0.5 * (np.trace(E[:3, :3]) - 1.0), 1.0), -1.0))


def umeyama(x, y, with_scale):  # x, y: 3xN, finds y ~ s R x + t
    mx, my = x.mean(1, keepdims=True), y.mean(1, keepdims=True)
    sx = np.mean(np.sum((x - mx) ** 2, 0))
    C = (y - my) @ (x - mx).T / x.shape[1]
    U, d, Vt = np.linalg.svd(C)
    S = np.eye(3)
    if np.linalg.det(U) * np.linalg.det(Vt) < 0:
        S[2, 2] = -1
    R = U @ S @ Vt
    s = np.trace(np.diag(d) @ S) / sx if with_scale else 1.0
    return R, my[:, 0] - s * R @ mx[:, 0], s


def evaluate(gt, est, align):
    keys = sorted(est)
    k0 = keys[0]
    g0, e0 = np.linalg.inv(gt[k0]), np.linalg.inv(est[k0])
    gt = {k: g0 @ T for k, T in gt.items()}
    est = {k: e0 @ T for k, T in est.items()}
    X = np.array([est[k][:3, 3] for k in keys]).T
    Y = np.array([gt[k][:3, 3] for k in keys]).T
    scale = 1.0
    if align == "scale":
        scale = np.sum(X * Y) / np.sum(X ** 2)
        for k in keys:
            est[k][:3, 3] *= scale
    elif align in ("6dof", "7dof"):
        R, t, scale = umeyama(X, Y, align == "7dof")
        A = np.eye(4)
        A[:3, :3], A[:3, 3] = R, t
        for k in keys:
            est[k][:3, 3] *= scale
            est[k] = A @ est[k]
    # Cumulative path distance: float32 in the devkit (align none), float64 in kitti-odom-eval (the
    # aligned modes); segments every 10 frames.
    real = np.float32 if align == "none" else np.float64
    n = len(gt)
    dist = np.zeros(n, dtype=real)
    for i in range(1, n):
        dist[i] = dist[i - 1] + real(np.linalg.norm(gt[i - 1][:3, 3] - gt[i][:3, 3]))
    errs = []
    for first in range(0, n, 10):
        for L in LENGTHS:
            above = np.nonzero(dist[first:] > dist[first] + real(L))[0]
            if above.size == 0:
                continue
            last = first + int(above[0])
            if first not in est or last not in est:
                continue
            E = np.linalg.inv(np.linalg.inv(est[first]) @ est[last]) @ (np.linalg.inv(gt[first]) @ gt[last])
            errs.append((np.linalg.norm(E[:3, 3]) / L, rot_err(E) / L))
    errs = np.array(errs)
    ate = np.sqrt(np.mean([np.sum((gt[k][:3, 3] - est[k][:3, 3]) ** 2) for k in keys]))
    rt, rr = [], []
    for k in keys:
        if k + 1 in est:
            E = np.linalg.inv(np.linalg.inv(gt[k]) @ gt[k + 1]) @ (np.linalg.inv(est[k]) @ est[k + 1])
            rt.append(np.linalg.norm(E[:3, 3]))
            rr.append(rot_err(E) * 180 / np.pi)
    return {"t_err_pct": 100 * errs[:, 0].mean(), "r_err_deg_per_100m": errs[:, 1].mean() * 180 / np.pi * 100,
            "ate_m": ate, "rpe_trans_m": np.mean(rt), "rpe_rot_deg": np.mean(rr), "segments": len(errs),
            "scale": scale}


def perturb(gt, seed):
    """Odometry with a scale error, a yaw drift and noise: realistic error magnitudes."""
    rng = np.random.default_rng(seed)
    keys = sorted(gt)
    est = {keys[0]: gt[keys[0]].copy()}
    for a, b in zip(keys, keys[1:]):
        rel = np.linalg.inv(gt[a]) @ gt[b]
        w = rng.normal(0, 2e-4, 3) + np.array([0, 3e-4, 0])
        th = np.linalg.norm(w)
        K = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]]) / th
        noise = np.eye(4)
        noise[:3, :3] = np.eye(3) + np.sin(th) * K + (1 - np.cos(th)) * K @ K
        noise[:3, 3] = rng.normal(0, 0.01, 3)
        rel = rel @ noise
        rel[:3, 3] *= 1.04
        est[b] = est[a] @ rel
    return est


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--nb-eval", required=True)
    ap.add_argument("--gt-dir", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--seqs", default="04,06,09")  # 06: float and double path distances end 2 segments differently
    args = ap.parse_args()
    os.makedirs(args.work, exist_ok=True)
    failures = 0
    for seq in args.seqs.split(","):
        gt_path = os.path.join(args.gt_dir, seq + ".txt")
        gt = load(gt_path)
        est = perturb(gt, int(seq))
        variants = {"full": est, "short": {k: v for k, v in est.items() if k < int(0.7 * len(gt))}}
        for vname, ev in variants.items():
            est_path = os.path.join(args.work, "%s_%s.txt" % (seq, vname))
            save(est_path, ev)
            for align in ("none", "scale", "6dof", "7dof"):
                out = os.path.join(args.work, "%s_%s_%s.json" % (seq, vname, align))
                subprocess.run([args.nb_eval, "--gt", gt_path, "--est", est_path, "--align", align, "--json", out],
                               check=True, stdout=subprocess.DEVNULL)
                got = json.load(open(out))
                ref = evaluate(load(gt_path), load(est_path), align)
                for key, want in ref.items():
                    ok = abs(got[key] - want) <= 1e-6 * max(1.0, abs(want))
                    failures += not ok
                    print("%s %-5s %-4s %-20s nb=%.9g ref=%.9g %s" % (seq, vname, align, key, got[key], want,
                                                                     "ok" if ok else "MISMATCH"))
    print("mismatches:", failures)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
