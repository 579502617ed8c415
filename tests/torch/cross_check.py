#!/usr/bin/python3
"""Independent PyTorch (Python) implementation of the NeuralBundler losses and view synthesis.

Usage: cross_check.py DIR. DIR holds manifest.txt ("name d0 d1 ..." a line) and <name>.bin (float64,
row-major) written by the C++ torch test: the inputs and the C++ outputs. Recomputes every output here
and exits 1 if any differs from the C++ one by more than 1e-5 (absolute).
"""
import os
import sys

import numpy as np
import torch
import torch.nn.functional as F

TOL = 1e-5


def load(d):
    out = {}
    with open(os.path.join(d, "manifest.txt")) as f:
        for line in f:
            parts = line.split()
            if not parts:
                continue
            shape = [int(x) for x in parts[1:]]
            data = np.fromfile(os.path.join(d, parts[0] + ".bin"), dtype=np.float64)
            out[parts[0]] = torch.from_numpy(data.reshape(shape) if shape else data.reshape(()))
    return out


def ssim(x, y):
    c1, c2 = 0.01 ** 2, 0.03 ** 2
    ch = x.shape[1]
    box = torch.full((ch, 1, 3, 3), 1.0 / 9.0, dtype=x.dtype)

    def mean3(t):
        return F.conv2d(F.pad(t, (1, 1, 1, 1), mode="reflect"), box, groups=ch)

    mx, my = mean3(x), mean3(y)
    vx = mean3(x * x) - mx ** 2
    vy = mean3(y * y) - my ** 2
    cxy = mean3(x * y) - mx * my
    return ((2 * mx * my + c1) * (2 * cxy + c2)) / ((mx ** 2 + my ** 2 + c1) * (vx + vy + c2))


def photometric(pred, target, a):
    l1 = (pred - target).abs().mean(1, keepdim=True)
    d = torch.clamp((1 - ssim(pred, target)) / 2, 0, 1).mean(1, keepdim=True)
    return a * d + (1 - a) * l1


def euler(e):
    rows = []
    for rx, ry, rz in e.tolist():
        cx, sx, cy, sy, cz, sz = np.cos(rx), np.sin(rx), np.cos(ry), np.sin(ry), np.cos(rz), np.sin(rz)
        Rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
        Ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
        Rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
        rows.append(Rx @ Ry @ Rz)
    return torch.tensor(np.stack(rows), dtype=e.dtype)


def pose_matrix(v):
    T = torch.eye(4, dtype=v.dtype).repeat(v.shape[0], 1, 1)
    T[:, :3, :3] = euler(v[:, 3:])
    T[:, :3, 3] = v[:, :3]
    return T


def synthesise(src, depth, T, K):
    b, _, h, w = depth.shape
    ys, xs = torch.meshgrid(torch.arange(h, dtype=src.dtype), torch.arange(w, dtype=src.dtype), indexing="ij")
    pix = torch.stack([xs, ys, torch.ones_like(xs)]).reshape(3, -1)
    out, valid = [], []
    for k in range(b):
        X = torch.linalg.inv(K[k]) @ pix * depth[k].reshape(1, -1)
        Xs = T[k, :3, :3] @ X + T[k, :3, 3:4]
        p = K[k] @ Xs
        z = p[2]
        u = p[0] / z.clamp(min=1e-3)
        v = p[1] / z.clamp(min=1e-3)
        gx, gy = 2 * u / (w - 1) - 1, 2 * v / (h - 1) - 1
        grid = torch.stack([gx, gy], -1).reshape(1, h, w, 2)
        out.append(F.grid_sample(src[k:k + 1], grid, mode="bilinear", padding_mode="border", align_corners=True)[0])
        ok = (z > 1e-3) & (gx.abs() <= 1 + 1e-5) & (gy.abs() <= 1 + 1e-5)
        valid.append(ok.reshape(1, h, w).to(src.dtype))
    return torch.stack(out), torch.stack(valid)


def edges(n):
    return [(i, j) for i in range(n) for j in range(n) if i != j]


def cycle_loss(T, n, scale_free=False):
    """scale_free: each term's translation entries divided by the mean length of its edges' translations."""
    idx = {e: k for k, e in enumerate(edges(n))}
    cycles = []
    for i in range(n):
        for j in range(n):
            if j <= i:
                continue
            cycles.append([(i, j), (j, i)])  # i -> j -> i
            for k in range(i + 1, n):
                if k != j:
                    cycles.append([(i, j), (j, k), (k, i)])  # i -> j -> k -> i
    eye = torch.eye(4, dtype=T.dtype)
    terms = []
    for c in cycles:
        m = T[:, idx[c[0]]]
        for e in c[1:]:
            m = T[:, idx[e]] @ m
        err = (m - eye)[:, :3, :].abs()
        if scale_free:
            length = torch.stack([torch.sqrt((T[:, idx[e], :3, 3] ** 2).sum(-1) + 1e-6) for e in c]).mean(0)
            err = torch.cat([err[:, :, :3].flatten(1), err[:, :, 3] / length[:, None]], 1)
        terms.append(err.mean())
    return torch.stack(terms).mean()


def smoothness(disp, img):
    d = disp / (disp.mean((2, 3), keepdim=True) + 1e-7)
    gx = (d[:, :, :, :-1] - d[:, :, :, 1:]).abs() * torch.exp(-(img[:, :, :, :-1] - img[:, :, :, 1:]).abs().mean(1, keepdim=True))
    gy = (d[:, :, :-1] - d[:, :, 1:]).abs() * torch.exp(-(img[:, :, :-1] - img[:, :, 1:]).abs().mean(1, keepdim=True))
    return gx.mean() + gy.mean()


def masked_mean(e, m):
    return (e * m).sum() / m.sum().clamp(min=1)


def masked_temporal(frames, depth, T, K, a, n, automask, min_reprojection):
    """Monodepth2's variants over every pixel: auto-masking takes per pixel the smaller of the warped and the
    unwarped source's error; minimum reprojection the best source per pixel; times N - 1 sources."""
    total = 0.0
    for i in range(n):
        errs = []
        for e, (ti, j) in enumerate(edges(n)):
            if ti != i:
                continue
            img, _ = synthesise(frames[:, j], depth[:, i], T[:, e], K)
            pe = photometric(img, frames[:, i], a)
            errs.append(torch.minimum(pe, photometric(frames[:, j], frames[:, i], a)) if automask else pe)
        err = torch.cat(errs, 1)
        total = total + (err.min(1, keepdim=True)[0] if min_reprojection else err).mean() * (n - 1)
    return total


def window_loss(t, a, w_temporal, w_stereo, w_cycle, w_smooth, min_depth, max_depth, temporal_level=0,
                automask=False, min_reprojection=False):
    """temporal_level > 0: the temporal term alone on the frames box-filtered 2^level times, K scaled."""
    frames, right, K = t["frames"], t["right"], t["K_window"]
    b, n, _, h, w = frames.shape
    f = 2 ** temporal_level
    hc, wc = h // f, w // f
    frames_c = F.avg_pool2d(frames.reshape(b * n, 3, h, w), f).reshape(b, n, 3, hc, wc) if f > 1 else frames
    K_c = K.clone()
    K_c[:, :2] /= f
    E = edges(n)
    T = torch.stack([pose_matrix(t["poses"][:, e]) for e in range(len(E))], 1)
    scales = sorted(k for k in t if k.startswith("disp"))
    temporal = stereo = smooth = 0.0

    def depth_of(ds, size):
        disp = ds if tuple(ds.shape[2:]) == size else F.interpolate(ds, size=size, mode="bilinear", align_corners=False)
        return (1 / (1 / max_depth + (1 / min_depth - 1 / max_depth) * disp)).reshape(b, n, 1, *size)

    for s, key in enumerate(scales):
        ds = t[key]
        depth = depth_of(ds, (h, w))
        depth_c = depth_of(ds, (hc, wc))
        if automask or min_reprojection:
            temporal = temporal + masked_temporal(frames_c, depth_c, T, K_c, a, n, automask, min_reprojection)
        for e, (i, j) in enumerate(E if not (automask or min_reprojection) else []):
            img, valid = synthesise(frames_c[:, j], depth_c[:, i], T[:, e], K_c)
            temporal = temporal + masked_mean(photometric(img, frames_c[:, i], a), valid)
        img, valid = synthesise(right, depth[:, 0], t["T_right_left"], K)
        stereo = stereo + masked_mean(photometric(img, frames[:, 0], a), valid)
        imgs = frames.reshape(b * n, 3, h, w)
        if s > 0:
            imgs = F.avg_pool2d(imgs, 2 ** s)
        smooth = smooth + smoothness(ds, imgs) / 2 ** s
    ns = len(scales)
    temporal, stereo, smooth = temporal / ns, stereo / ns, smooth / ns
    return w_temporal * temporal + w_stereo * stereo + w_cycle * cycle_loss(T, n) + w_smooth * smooth


def main():
    t = load(sys.argv[1])
    p = t["params"].tolist()  # ssim weight, loss weights (temporal, stereo, cycle, smoothness), min/max depth
    a = p[0]
    checks = {
        "out_ssim": ssim(t["img_a"], t["img_b"]),
        "out_photometric": photometric(t["img_a"], t["img_b"], a),
        "out_rotation": euler(t["euler"]),
        "out_synth_image": synthesise(t["img_b"], t["depth"], pose_matrix(t["pose_vec"]), t["K"])[0],
        "out_synth_valid": synthesise(t["img_b"], t["depth"], pose_matrix(t["pose_vec"]), t["K"])[1],
        "out_cycle": cycle_loss(torch.stack([pose_matrix(t["poses"][:, e]) for e in range(t["poses"].shape[1])], 1),
                                t["frames"].shape[1]),
        "out_cycle_scale_free": cycle_loss(torch.stack([pose_matrix(t["poses"][:, e]) for e in range(t["poses"].shape[1])], 1),
                                           t["frames"].shape[1], scale_free=True),
        "out_smoothness": smoothness(t["disp0"], t["frames"].reshape(-1, 3, *t["frames"].shape[3:])),
        "out_window_loss": window_loss(t, a, *p[1:]),
        "out_window_loss_coarse": window_loss(t, a, *p[1:], temporal_level=1),
        "out_window_loss_automask": window_loss(t, a, *p[1:], automask=True),
        "out_window_loss_min_reprojection": window_loss(t, a, *p[1:], min_reprojection=True),
        "out_window_loss_both": window_loss(t, a, *p[1:], automask=True, min_reprojection=True),
    }
    worst = 0.0
    for name, ref in checks.items():
        diff = (ref - t[name]).abs().max().item()
        worst = max(worst, diff)
        print(f"{name}: max |C++ - Python| = {diff:.3g}")
    if worst > TOL:
        print(f"FAIL: difference {worst:.3g} > {TOL}")
        sys.exit(1)
    print("OK")


if __name__ == "__main__":
    main()
