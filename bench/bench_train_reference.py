#!/usr/bin/python3
"""PyTorch (Python) reference of one nb_train step, for bench_train's throughput comparison.

The same networks (ResNet encoder + nearest-upsampling decoder, 7-conv pose net), the same window
objective (temporal over all edges, stereo, cycle, smoothness, multi-scale) and Adam, written
independently in Python. Prints one JSON line: seconds per step, parameter count, peak RSS.
"""
import argparse
import json
import resource
import time

import torch
import torch.nn as nn
import torch.nn.functional as F


class Block(nn.Module):
    def __init__(self, cin, width, stride, bottleneck):
        super().__init__()
        out = 4 * width if bottleneck else width
        if bottleneck:
            layers = [nn.Conv2d(cin, width, 1, bias=False), nn.BatchNorm2d(width), nn.ReLU(True),
                      nn.Conv2d(width, width, 3, stride, 1, bias=False), nn.BatchNorm2d(width), nn.ReLU(True),
                      nn.Conv2d(width, out, 1, bias=False), nn.BatchNorm2d(out)]
        else:
            layers = [nn.Conv2d(cin, width, 3, stride, 1, bias=False), nn.BatchNorm2d(width), nn.ReLU(True),
                      nn.Conv2d(width, out, 3, 1, 1, bias=False), nn.BatchNorm2d(out)]
        self.body = nn.Sequential(*layers)
        self.short = None
        if stride != 1 or cin != out:
            self.short = nn.Sequential(nn.Conv2d(cin, out, 1, stride, bias=False), nn.BatchNorm2d(out))
        self.out = out

    def forward(self, x):
        return torch.relu(self.body(x) + (self.short(x) if self.short is not None else x))


class DepthNet(nn.Module):
    def __init__(self, depth, scales):
        super().__init__()
        blocks = {18: [2, 2, 2, 2], 34: [3, 4, 6, 3], 50: [3, 4, 6, 3]}[depth]
        bott = depth == 50
        self.conv1 = nn.Conv2d(3, 64, 7, 2, 3, bias=False)
        self.bn1 = nn.BatchNorm2d(64)
        self.pool = nn.MaxPool2d(3, 2, 1)
        enc, cin, self.stages = [64], 64, nn.ModuleList()
        for s, (n, w) in enumerate(zip(blocks, [64, 128, 256, 512])):
            layers = []
            for b in range(n):
                layers.append(Block(cin, w, 2 if (b == 0 and s > 0) else 1, bott))
                cin = layers[-1].out
            self.stages.append(nn.Sequential(*layers))
            enc.append(cin)
        dec = [16, 32, 64, 128, 256]
        self.scales = scales
        self.up0, self.up1, self.disp = nn.ModuleDict(), nn.ModuleDict(), nn.ModuleDict()
        for i in range(4, -1, -1):
            self.up0[str(i)] = nn.Conv2d(enc[4] if i == 4 else dec[i + 1], dec[i], 3)
            self.up1[str(i)] = nn.Conv2d(dec[i] + (enc[i - 1] if i > 0 else 0), dec[i], 3)
            if i < scales:
                self.disp[str(i)] = nn.Conv2d(dec[i], 1, 3)

    @staticmethod
    def conv(m, x):
        return m(F.pad(x, (1, 1, 1, 1), mode="reflect"))

    def forward(self, x):
        f = [torch.relu(self.bn1(self.conv1((x - 0.45) / 0.225)))]
        y = self.pool(f[0])
        for st in self.stages:
            y = st(y)
            f.append(y)
        x, out = f[4], [None] * self.scales
        for i in range(4, -1, -1):
            x = F.elu(self.conv(self.up0[str(i)], x))
            x = F.interpolate(x, scale_factor=2, mode="nearest")
            if i > 0:
                x = torch.cat([x, f[i - 1]], 1)
            x = F.elu(self.conv(self.up1[str(i)], x))
            if i < self.scales:
                out[i] = torch.sigmoid(self.conv(self.disp[str(i)], x))
        return out


class PoseNet(nn.Module):
    def __init__(self, n):
        super().__init__()
        layers, cin = [], 3 * n
        for w, k in zip([16, 32, 64, 128, 256, 256, 256], [7, 5, 3, 3, 3, 3, 3]):
            layers += [nn.Conv2d(cin, w, k, 2, k // 2), nn.ReLU(True)]
            cin = w
        layers += [nn.Conv2d(cin, cin, 1), nn.ReLU(True), nn.Conv2d(cin, 6 * n * (n - 1), 1)]
        self.body = nn.Sequential(*layers)

    def forward(self, x):
        return 0.01 * self.body((x - 0.45) / 0.225).mean((2, 3)).view(x.shape[0], -1, 6)


def euler(e):
    x, y, z = e[:, 0], e[:, 1], e[:, 2]
    o, zr = torch.ones_like(x), torch.zeros_like(x)
    Rx = torch.stack([o, zr, zr, zr, x.cos(), -x.sin(), zr, x.sin(), x.cos()], 1).view(-1, 3, 3)
    Ry = torch.stack([y.cos(), zr, y.sin(), zr, o, zr, -y.sin(), zr, y.cos()], 1).view(-1, 3, 3)
    Rz = torch.stack([z.cos(), -z.sin(), zr, z.sin(), z.cos(), zr, zr, zr, o], 1).view(-1, 3, 3)
    return Rx @ Ry @ Rz


def pose_mat(v):
    top = torch.cat([euler(v[:, 3:]), v[:, :3, None]], 2)
    bottom = torch.tensor([0.0, 0, 0, 1]).view(1, 1, 4).expand(v.shape[0], 1, 4)
    return torch.cat([top, bottom], 1)


def warp(src, depth, T, K, Kinv):
    b, _, h, w = depth.shape
    ys, xs = torch.meshgrid(torch.arange(h, dtype=src.dtype), torch.arange(w, dtype=src.dtype), indexing="ij")
    pix = torch.stack([xs, ys, torch.ones_like(xs)]).view(1, 3, -1)
    X = (Kinv @ pix) * depth.view(b, 1, -1)
    p = K @ (T[:, :3, :3] @ X + T[:, :3, 3:])
    z = p[:, 2]
    u, v = p[:, 0] / z.clamp(min=1e-3), p[:, 1] / z.clamp(min=1e-3)
    gx, gy = 2 * u / (w - 1) - 1, 2 * v / (h - 1) - 1
    img = F.grid_sample(src, torch.stack([gx, gy], 2).view(b, h, w, 2), padding_mode="border", align_corners=True)
    valid = ((z > 1e-3) & (gx.abs() <= 1 + 1e-5) & (gy.abs() <= 1 + 1e-5)).float().view(b, 1, h, w)
    return img, valid


def ssim(x, y):
    pool = lambda t: F.avg_pool2d(F.pad(t, (1, 1, 1, 1), mode="reflect"), 3, 1)
    mx, my = pool(x), pool(y)
    sx, sy, sxy = pool(x * x) - mx ** 2, pool(y * y) - my ** 2, pool(x * y) - mx * my
    c1, c2 = 0.01 ** 2, 0.03 ** 2
    return ((2 * mx * my + c1) * (2 * sxy + c2)) / ((mx ** 2 + my ** 2 + c1) * (sx + sy + c2))


def photo(a, b, alpha=0.25):
    return alpha * ((1 - ssim(a, b)) / 2).clamp(0, 1).mean(1, True) + (1 - alpha) * (a - b).abs().mean(1, True)


def loss_fn(frames, right, K, Kinv, T_rl, disps, poses, n):
    b, _, _, h, w = frames.shape
    E = [(i, j) for i in range(n) for j in range(n) if i != j]
    T = pose_mat(poses.reshape(-1, 6)).view(b, len(E), 4, 4)
    total = 0.0
    for s, ds in enumerate(disps):
        d = F.interpolate(ds, size=(h, w), mode="bilinear", align_corners=False) if s else ds
        depth = (1 / (0.01 + (10 - 0.01) * d)).view(b, n, 1, h, w)
        for e, (i, j) in enumerate(E):
            img, m = warp(frames[:, j], depth[:, i], T[:, e], K, Kinv)
            total = total + (photo(img, frames[:, i]) * m).sum() / m.sum().clamp(min=1)
        img, m = warp(right, depth[:, 0], T_rl, K, Kinv)
        total = total + (photo(img, frames[:, 0]) * m).sum() / m.sum().clamp(min=1)
        imgs = frames.view(b * n, 3, h, w)
        if s:
            imgs = F.avg_pool2d(imgs, 2 ** s)
        dn = ds / (ds.mean((2, 3), True) + 1e-7)
        sm = ((dn[..., :-1] - dn[..., 1:]).abs() * torch.exp(-(imgs[..., :-1] - imgs[..., 1:]).abs().mean(1, True))).mean() + \
             ((dn[..., :-1, :] - dn[..., 1:, :]).abs() * torch.exp(-(imgs[..., :-1, :] - imgs[..., 1:, :]).abs().mean(1, True))).mean()
        total = total + 1e-3 * sm / 2 ** s
    cyc = []
    idx = {e: k for k, e in enumerate(E)}
    for i in range(n):
        for j in range(i + 1, n):
            cyc.append(T[:, idx[(j, i)]] @ T[:, idx[(i, j)]])
            for k in range(i + 1, n):
                if k != j:
                    cyc.append(T[:, idx[(k, i)]] @ T[:, idx[(j, k)]] @ T[:, idx[(i, j)]])
    eye = torch.eye(4)[:3]
    total = total / len(disps) + 0.1 * (torch.stack(cyc, 1)[:, :, :3] - eye).abs().mean()
    return total


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--width", type=int, default=416)
    ap.add_argument("--height", type=int, default=128)
    ap.add_argument("--batch", type=int, default=4)
    ap.add_argument("--window", type=int, default=3)
    ap.add_argument("--encoder", type=int, default=50)
    ap.add_argument("--scales", type=int, default=4)
    ap.add_argument("--steps", type=int, default=5)
    ap.add_argument("--warmup", type=int, default=1)
    ap.add_argument("--threads", type=int, default=2)
    a = ap.parse_args()
    torch.set_num_threads(a.threads)
    torch.manual_seed(0)
    n, b, h, w = a.window, a.batch, a.height, a.width
    depth_net, pose_net = DepthNet(a.encoder, a.scales), PoseNet(n)
    params = list(depth_net.parameters()) + list(pose_net.parameters())
    opt = torch.optim.Adam(params, lr=1e-4)
    frames, right = torch.rand(b, n, 3, h, w), torch.rand(b, 3, h, w)
    K = torch.tensor([[0.58 * w, 0, 0.5 * w], [0, 1.92 * h, 0.5 * h], [0, 0, 1.0]]).expand(b, 3, 3)
    Kinv = torch.linalg.inv(K)
    T_rl = torch.eye(4).repeat(b, 1, 1)
    T_rl[:, 0, 3] = -0.54
    times = []
    for it in range(a.warmup + a.steps):
        t0 = time.perf_counter()
        disps = depth_net(frames.view(b * n, 3, h, w))
        poses = pose_net(frames.view(b, n * 3, h, w))
        loss = loss_fn(frames, right, K, Kinv, T_rl, disps, poses, n)
        opt.zero_grad()
        loss.backward()
        opt.step()
        if it >= a.warmup:
            times.append(time.perf_counter() - t0)
    times.sort()
    print(json.dumps({"step_s_median": times[len(times) // 2], "step_s_mean": sum(times) / len(times),
                      "params": sum(p.numel() for p in params),
                      "peak_rss_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0}))


if __name__ == "__main__":
    main()
