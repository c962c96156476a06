#!/usr/bin/env python3
"""PyTorch reference for the "denoiser training" line of `armo bench rig --train-config C`: the same
point encoder + latent denoiser (crates/armo-nn/src/points.rs, diffusion.rs and nn.rs), the same
batch shape, the same v-prediction loss and the same clipped AdamW step, timed the same way
(crates/armo-train/src/bench.rs, `denoiser`: 2 warm-up steps, then the median of 3 steps on a fixed
batch; making the batch is outside the timing).

    armo bench rig --train-config configs/rig-small.json
    python bench/pytorch_denoiser.py --config configs/rig-small.json --steps 3 --threads 2

(armo's bench has no thread flag: rayon uses every core, 2 on the 2-core machine.)

armo splits the batch (train.batch_size, 32) into train.parallel_shards (2) shards of 16 and runs
each shard's forward and backward pass at once on rayon's pool, through its own copy of the
parameters, then sums the gradients and takes one AdamW step. The counterpart here is one pass over
the whole batch with PyTorch's intra-op threads (`--threads 2`); the loss is the same (the sum over
the shards of each shard's summed per-example loss, divided by the batch size, is the batch mean).

The point features are the same width and layout as armo's (xyz, sin/cos(2^k·π·x) per coordinate,
then the normal) but of random points, not of generated meshes: only their shape matters for speed.
Needs only `torch` (CPU build is enough). Prints the parameter count and training examples/s.
"""
import argparse
import json
import math
import os

import torch
import torch.nn as nn
import torch.nn.functional as F

# The same pre-LayerNorm self-attention and cross-attention blocks as armo's nn.rs (exact GELU,
# LayerNorm eps 1e-5, biases on every Linear) and the same timed training step, shared with the ArAE
# reference.
from pytorch_arae import Block, CrossBlock, timed_steps


def point_features(b, n, bands):
    """[B, N, 3·(1+2·bands)+3]: per coordinate x, then sin/cos(2^k·π·x) for k < bands; the normal."""
    xyz = torch.rand(b, n, 3) * 2 - 1
    normal = F.normalize(torch.randn(b, n, 3), dim=-1)
    a = xyz[..., None] * (2.0 ** torch.arange(bands) * math.pi)
    fourier = torch.stack([a.sin(), a.cos()], -1).flatten(-2)
    return torch.cat([torch.cat([xyz[..., None], fourier], -1).flatten(-2), normal], -1)


def cosine_alpha_bar(timesteps, s=0.008):
    """ᾱ(t) for t = 0..=T, β clamped at 0.999 (Schedule::cosine)."""
    f = lambda t: math.cos((t / timesteps + s) / (1 + s) * math.pi / 2) ** 2
    alpha_bar = [1.0]
    for t in range(1, timesteps + 1):
        alpha_bar.append(alpha_bar[-1] * (1 - min(1 - f(t) / f(t - 1), 0.999)))
    return torch.tensor(alpha_bar, dtype=torch.float64)


class PointEncoder(nn.Module):
    """Learnable queries cross-attend to the embedded points, then self-attend: shape tokens."""

    def __init__(self, c, d):
        super().__init__()
        self.embedding = nn.Linear(3 * (1 + 2 * c["point_bands"]) + 3, d)
        self.queries = nn.Parameter(torch.randn(c["point_tokens"], d) * 0.02)
        self.cross = CrossBlock(d, c["heads"], c["mlp_ratio"])
        self.blocks = nn.ModuleList(Block(d, c["heads"], c["mlp_ratio"]) for _ in range(c["point_layers"]))
        self.norm = nn.LayerNorm(d)

    def forward(self, features):
        q = self.queries.unsqueeze(0).expand(features.shape[0], -1, -1)
        h = self.cross(q, self.embedding(features), None)
        for block in self.blocks:
            h = block(h, False)
        return self.norm(h)


class Layer(nn.Module):
    """One denoiser layer: the latent tokens attend to each other, then to the shape."""

    def __init__(self, d, heads, ratio):
        super().__init__()
        self.attend, self.look = Block(d, heads, ratio), CrossBlock(d, heads, ratio)

    def forward(self, h, shape):
        return self.look(self.attend(h, False), shape, None)


class Denoiser(nn.Module):
    def __init__(self, c):
        super().__init__()
        d = self.d = c["d_model"]
        self.shape = PointEncoder(c, d)
        self.no_shape = nn.Parameter(torch.randn(c["point_tokens"], d) * 0.02)
        self.input = nn.Linear(c["latent_channels"], d)
        self.position = nn.Parameter(torch.randn(c["latent_tokens"], d) * 0.02)
        self.time_hidden, self.time_out = nn.Linear(d, d), nn.Linear(d, d)
        self.layers = nn.ModuleList(Layer(d, c["heads"], c["mlp_ratio"]) for _ in range(c["layers"]))
        self.norm_out = nn.LayerNorm(d)
        self.output = nn.Linear(d, c["latent_channels"])

    def time_embedding(self, times):
        """[B, 1, D]: sin of t·10000^(-k/(D/2)) for k < D/2, then cos, through a GELU MLP."""
        half = self.d // 2
        a = times.double()[:, None] * torch.exp(-math.log(10_000) * torch.arange(half, dtype=torch.float64) / half)
        e = torch.cat([a.sin(), a.cos()], -1).float()[:, None, :]
        return self.time_out(F.gelu(self.time_hidden(e)))

    def forward(self, x, times, shape):
        m = x.shape[1]
        time = self.time_embedding(times)
        # The time is added to every latent token and also rides along as a token of its own.
        h = torch.cat([time, self.input(x) + self.position + time], 1)
        for layer in self.layers:
            h = layer(h, shape)
        return self.output(self.norm_out(h[:, 1 : m + 1]))

    def loss(self, points, x0, eps, times, dropped, alpha_bar):
        """Mean squared error of v = √ᾱ·ε − √(1−ᾱ)·x₀ (Denoiser::loss_sum / batch size)."""
        b, m, c = x0.shape
        a = alpha_bar[times].float()[:, None, None]
        signal, noise_level = a.sqrt(), (1 - a).sqrt()
        noisy = signal * x0 + noise_level * eps
        v = signal * eps - noise_level * x0
        condition = self.shape(points) * (1 - dropped) + self.no_shape * dropped
        predicted = self.forward(noisy, times, condition)
        return (predicted - v).pow(2).sum() / (m * c) / b


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--config", default="configs/rig-small.json")
    ap.add_argument("--batch", type=int, help="default: the config's train.batch_size")
    ap.add_argument("--steps", type=int, default=3, help="timed steps after 2 warm-up steps (armo: 3)")
    ap.add_argument("--threads", type=int, default=os.cpu_count())
    a = ap.parse_args()
    torch.set_num_threads(a.threads)
    torch.manual_seed(0)
    run = json.load(open(a.config))
    c, train = run["model"], run["train"]
    b = a.batch or train["batch_size"]
    model = Denoiser(c)
    params = sum(p.numel() for p in model.parameters())

    # The fixed batch, as armo's bench makes it: Gaussian latents and noise, no shape dropped
    # (the dropout mix is still computed), timesteps 1 + (37·k mod T) for the k-th example of each
    # shard. Not timed.
    m, ch, T = c["latent_tokens"], c["latent_channels"], c["timesteps"]
    size = -(-b // max(train.get("parallel_shards", 1), 1))
    times = torch.tensor([1 + ((k % size) * 37) % T for k in range(b)])
    points = point_features(b, c["points"], c["point_bands"])
    x0, eps = torch.randn(b, m, ch), torch.randn(b, m, ch)
    dropped = torch.zeros(b, 1, 1)
    alpha_bar = cosine_alpha_bar(T)

    # armo's bench step: lr 1e-4, betas (0.9, 0.99), eps 1e-8, weight decay 0.01 on matrices only
    # (rank ≥ 2: weights, queries, positions, no-shape tokens; not biases or LayerNorms), gradients
    # clipped to global norm 1.0 first.
    decay = [p for p in model.parameters() if p.dim() >= 2]
    rest = [p for p in model.parameters() if p.dim() < 2]
    groups = [{"params": decay, "weight_decay": 0.01}, {"params": rest, "weight_decay": 0.0}]
    opt = torch.optim.AdamW(groups, lr=1e-4, betas=(0.9, 0.99), eps=1e-8)

    def loss_fn():
        loss = model.loss(points, x0, eps, times, dropped, alpha_bar)
        loss.item()  # armo reads its loss back inside the step
        return loss

    step_times, loss = timed_steps(model, opt, loss_fn, max(a.steps, 1))
    step = sorted(step_times)[len(step_times) // 2]  # armo's median: the upper one of an even count
    print(
        f"PyTorch {torch.__version__} denoiser training ({a.config}, {params} parameters, batch {b}, "
        f"{c['points']} points, {a.threads} threads): {step:.3f} s/step, {b / step:.1f} examples/s "
        f"(loss {loss.item():.4f})"
    )


if __name__ == "__main__":
    main()
