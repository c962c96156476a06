#!/usr/bin/env python3
"""PyTorch reference for `armo bench model`: the same ArAE (crates/armo-nn/src/arae.rs and
nn.rs), the same batch shape and the same AdamW step, timed the same way.

    python bench/pytorch_arae.py --config configs/arae-small.json --batch 16 --joints 32

Needs only `torch` (CPU build is enough). Prints training tokens/s and decode ms/token.
"""
import argparse
import json
import math
import os
import statistics
import time

import torch
import torch.nn as nn
import torch.nn.functional as F


class Attention(nn.Module):
    def __init__(self, d, heads):
        super().__init__()
        self.q, self.k, self.v, self.o = (nn.Linear(d, d) for _ in range(4))
        self.heads = heads

    def split(self, x):
        b, t, d = x.shape
        return x.view(b, t, self.heads, d // self.heads).transpose(1, 2)

    def forward(self, x, context, mask=None, causal=False):
        q, k, v = self.split(self.q(x)), self.split(self.k(context)), self.split(self.v(context))
        out = F.scaled_dot_product_attention(q, k, v, attn_mask=mask, is_causal=causal)
        b, h, t, dh = out.shape
        return self.o(out.transpose(1, 2).reshape(b, t, h * dh))

    def forward_cached(self, x, cache):
        q, k, v = self.split(self.q(x)), self.split(self.k(x)), self.split(self.v(x))
        if cache:
            k, v = torch.cat([cache[0], k], 2), torch.cat([cache[1], v], 2)
        causal = q.shape[2] > 1
        out = F.scaled_dot_product_attention(q, k, v, is_causal=causal)
        cache[:] = [k, v]
        b, h, t, dh = out.shape
        return self.o(out.transpose(1, 2).reshape(b, t, h * dh))


class Mlp(nn.Module):
    def __init__(self, d, hidden):
        super().__init__()
        self.up, self.down = nn.Linear(d, hidden), nn.Linear(hidden, d)

    def forward(self, x):
        return self.down(F.gelu(self.up(x)))


class Block(nn.Module):
    def __init__(self, d, heads, ratio):
        super().__init__()
        self.n1, self.att, self.n2, self.mlp = nn.LayerNorm(d), Attention(d, heads), nn.LayerNorm(d), Mlp(d, ratio * d)

    def forward(self, x, causal):
        h = self.n1(x)
        x = x + self.att(h, h, causal=causal)
        return x + self.mlp(self.n2(x))

    def forward_cached(self, x, cache):
        x = x + self.att.forward_cached(self.n1(x), cache)
        return x + self.mlp(self.n2(x))


class CrossBlock(nn.Module):
    def __init__(self, d, heads, ratio):
        super().__init__()
        self.nq, self.nc, self.att = nn.LayerNorm(d), nn.LayerNorm(d), Attention(d, heads)
        self.n2, self.mlp = nn.LayerNorm(d), Mlp(d, ratio * d)

    def forward(self, x, context, mask):
        x = x + self.att(self.nq(x), self.nc(context), mask=mask)
        return x + self.mlp(self.n2(x))


class ArAE(nn.Module):
    def __init__(self, c):
        super().__init__()
        d, vocab = c["d_model"], c["bins"] + 3
        self.joint = nn.Linear(6 * (1 + 2 * c["frequency_bands"]), d)
        self.order = nn.Embedding(c["max_joints"], d)
        self.queries = nn.Parameter(torch.randn(c["latent_tokens"], d) * 0.02)
        self.cross = CrossBlock(d, c["heads"], c["mlp_ratio"])
        self.encoder = nn.ModuleList(Block(d, c["heads"], c["mlp_ratio"]) for _ in range(c["encoder_layers"]))
        self.norm_latent, self.to_latent = nn.LayerNorm(d), nn.Linear(d, c["latent_channels"])
        self.from_latent = nn.Linear(c["latent_channels"], d)
        self.latent_position = nn.Parameter(torch.randn(c["latent_tokens"], d) * 0.02)
        self.tok = nn.Embedding(vocab, d)
        self.pos = nn.Embedding(1 + 6 * c["max_joints"], d)
        self.decoder = nn.ModuleList(Block(d, c["heads"], c["mlp_ratio"]) for _ in range(c["decoder_layers"]))
        self.norm_out, self.head = nn.LayerNorm(d), nn.Linear(d, vocab)

    def encode(self, features, keep):
        b = features.shape[0]
        q = self.queries.unsqueeze(0).expand(b, -1, -1)
        joints = self.joint(features) + self.order(torch.arange(features.shape[1]))
        h = self.cross(q, joints, keep[:, None, None, :])
        for blk in self.encoder:
            h = blk(h, False)
        return self.to_latent(self.norm_latent(h))

    def prefix(self, latent):
        return self.from_latent(latent) + self.latent_position

    def logits(self, latent, inputs):
        m, t = latent.shape[1], inputs.shape[1]
        pos = torch.arange(t)
        h = torch.cat([self.prefix(latent), self.tok(inputs) + self.pos(pos)], 1)
        for blk in self.decoder:
            h = blk(h, True)
        return self.head(self.norm_out(h[:, m:]))

    def step(self, h, caches):
        for blk, cache in zip(self.decoder, caches):
            h = blk.forward_cached(h, cache)
        return self.head(self.norm_out(h[:, -1]))



def timed_steps(model, opt, loss_fn, steps):
    """Seconds of each of `steps` training steps (loss, backward, clip to global norm 1, AdamW),
    after 2 untimed warm-up steps, as armo's benches time them; the last loss too."""
    times = []
    for i in range(steps + 2):
        start = time.perf_counter()
        loss = loss_fn()
        opt.zero_grad(set_to_none=True)
        loss.backward()
        torch.nn.utils.clip_grad_norm_(model.parameters(), 1.0)
        opt.step()
        if i >= 2:
            times.append(time.perf_counter() - start)
    return times, loss

def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--config", default="configs/arae-small.json")
    ap.add_argument("--batch", type=int, default=16)
    ap.add_argument("--joints", type=int, default=32)
    ap.add_argument("--steps", type=int, default=5)
    ap.add_argument("--threads", type=int, default=os.cpu_count())
    a = ap.parse_args()
    torch.set_num_threads(a.threads)
    torch.manual_seed(0)
    c = json.load(open(a.config))["model"]
    model = ArAE(c)
    params = sum(p.numel() for p in model.parameters())
    b, j = a.batch, a.joints
    t = 6 * j + 1
    features = torch.randn(b, j, 6 * (1 + 2 * c["frequency_bands"]))
    keep = torch.ones(b, j, dtype=torch.bool)
    inputs = torch.randint(0, c["bins"], (b, t))
    targets = torch.randint(0, c["bins"], (b, t))
    opt = torch.optim.AdamW(model.parameters(), lr=1e-4, betas=(0.9, 0.99), eps=1e-8, weight_decay=0.01)

    def loss_fn():
        logits = model.logits(model.encode(features, keep), inputs)
        return F.cross_entropy(logits.reshape(b * t, -1), targets.reshape(-1))

    times, _ = timed_steps(model, opt, loss_fn, a.steps)
    step = statistics.median(times)
    per_token = []
    with torch.inference_mode():
        latent = model.encode(features[:1], keep[:1])
        for _ in range(3):
            start = time.perf_counter()
            caches = [[] for _ in model.decoder]
            h = torch.cat([model.prefix(latent), model.tok(torch.tensor([[c["bins"] + 1]])) + model.pos(torch.tensor([0]))], 1)
            logits = model.step(h, caches)
            n = 6 * j
            for p in range(1, n + 1):
                tok = logits.argmax(-1, keepdim=True)
                logits = model.step(model.tok(tok) + model.pos(torch.tensor([p])), caches)
            per_token.append((time.perf_counter() - start) * 1000 / n)
    print(
        f"PyTorch {torch.__version__} ArAE {a.config} ({params} parameters), batch {b} x {j} joints = "
        f"{b * t} tokens/step, {a.threads} threads:\n"
        f"  training: {step:.3f} s/step, {b * t / step:.0f} tokens/s\n"
        f"  decoding: {statistics.median(per_token):.2f} ms/token (batch 1, KV cache)"
    )


if __name__ == "__main__":
    main()
