#!/usr/bin/python3
"""The small preset's training step in PyTorch on the CPU: nvs-bench's train_step
(bench/train_bench.cpp) runs this in the same run and reports it as the step's reference.

    /usr/bin/python3 bench/torch_train_step.py [--config FILE] [--runs N] [--batch B]

The model is tests/reference/nvs_torch.py's NvsModel (the same modules, widths and state_dict
keys as trainer/model/), built from a model config: presets/small.json, read when the script
runs, unless --config names another (nvs-bench passes the config it runs, model::to_json's
output, so both sides build the same model). As in train_bench.cpp: the preset's batch (--batch) x all the views,
images uniform in [-1, 1], targets uniform in [0, 1], base view 3, Adam with the config's
settings (and clip_grad_norm_ when max_grad_norm > 0), Pix2Vox's initialisation. One step is
zero_grad, forward, loss, backward and the optimizer step; one warm-up step, then --runs
timed ones. Two threads (this machine's cores), and glibc's malloc tuned as DESIGN.md section 3
says (without it PyTorch's NCHW convolutions run ~5x slower): the script runs itself again
with those variables when they are not set.

Prints one JSON object on stdout: samples_per_s, median_ms, runs, batch, views, parameters (the
sum of numel over the parameters), gflop_forward_per_sample (2 per multiply-add of every
convolution and linear layer, counted on the warm-up step as config.hpp's estimate_flops
counts them), threads, torch. Without PyTorch it prints {"error": ...} and exits with 2.
"""
import argparse
import json
import os
import statistics
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MALLOC = {"MALLOC_MMAP_THRESHOLD_": "33554432", "MALLOC_TRIM_THRESHOLD_": "4294967296"}
THREADS = 2
BASE_VIEW = 3  # train_bench.cpp's


def counted_flops(model, run):
    """Runs run() with hooks on model's convolutions and linear layers; returns (its result, FLOPs)."""
    import torch.nn as nn
    total = [0]

    def conv(m, inp, out):  # per output point: every input channel times the kernel
        total[0] += 2 * out.numel() * m.weight[0].numel()

    def tconv(m, inp, out):  # per input point: every output channel times the kernel
        total[0] += 2 * inp[0].numel() * m.weight[0].numel()

    def linear(m, inp, out):
        total[0] += 2 * out.numel() * m.in_features

    hooks = []
    for m in model.modules():
        if isinstance(m, (nn.Conv2d, nn.Conv3d)):
            hooks.append(m.register_forward_hook(conv))
        elif isinstance(m, nn.ConvTranspose3d):
            hooks.append(m.register_forward_hook(tconv))
        elif isinstance(m, nn.Linear):
            hooks.append(m.register_forward_hook(linear))
    result = run()
    for h in hooks:
        h.remove()
    return result, total[0]


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--config", default=os.path.join(ROOT, "presets", "small.json"), help="a complete model config (JSON)")
    parser.add_argument("--runs", type=int, default=7, help="timed steps after one warm-up")
    parser.add_argument("--batch", type=int, default=1)
    args = parser.parse_args()
    if args.runs < 1 or args.batch < 1:
        parser.error("--runs and --batch must be at least 1")

    if any(os.environ.get(k) != v for k, v in MALLOC.items()):
        os.execve(sys.executable, [sys.executable] + sys.argv, {**os.environ, **MALLOC})
    try:
        import torch
    except ImportError as e:
        print(json.dumps({"error": f"{sys.executable} has no PyTorch ({e})"}))
        sys.exit(2)
    sys.path.insert(0, os.path.join(ROOT, "tests", "reference"))
    from nvs_torch import NvsModel, pix2vox_init, weighted_bce

    with open(args.config) as f:
        config = json.load(f)
    if "base" in config:
        sys.exit(f"{args.config}: a complete config is needed ('base' presets are merged by nvs, not here)")
    torch.set_num_threads(THREADS)
    torch.manual_seed(0)
    model = NvsModel(config)
    pix2vox_init(model)
    model.train()
    B, V, H = args.batch, model.views, config["image_size"]
    images = torch.rand(B, V, 3, H, H) * 2 - 1
    voxels = torch.rand(B, config["voxel_dim"] ** 3)
    base = [BASE_VIEW if model.nvs else 0] * B
    a = config["training"]["optimizer"]
    named = [(n, q) for n, q in model.named_parameters() if q.requires_grad]
    trained = [q for _, q in named]
    # NVS-Net's own layers in a param group at lr x nvs_net_lr_scale (1 when the config has none).
    head = [q for n, q in named if n.startswith("nvs_net.")]
    rest = [q for n, q in named if not n.startswith("nvs_net.")]
    groups = [{"params": rest}] + ([{"params": head, "lr": a["lr"] * a.get("nvs_net_lr_scale", 1.0)}] if head else [])
    adam = torch.optim.Adam(groups, lr=a["lr"], betas=(a["beta1"], a["beta2"]), eps=a["eps"], weight_decay=a["weight_decay"])

    def step():
        adam.zero_grad()
        p, v = model(images, base)
        loss = weighted_bce(p, v, voxels)
        loss.backward()
        if a["max_grad_norm"] > 0:
            torch.nn.utils.clip_grad_norm_(trained, a["max_grad_norm"])
        adam.step()

    _, flops = counted_flops(model, step)  # the warm-up
    times = []
    for _ in range(args.runs):
        t0 = time.perf_counter()
        step()
        times.append((time.perf_counter() - t0) * 1e3)
    ms = statistics.median(times)
    print(json.dumps({"samples_per_s": B / ms * 1e3, "median_ms": ms, "runs": args.runs, "batch": B, "views": V,
                      "parameters": sum(q.numel() for q in model.parameters()),
                      "gflop_forward_per_sample": flops / B * 1e-9, "threads": THREADS, "torch": torch.__version__}))


if __name__ == "__main__":
    main()
