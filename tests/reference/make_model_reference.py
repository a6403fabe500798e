#!/usr/bin/python3
"""Writes the PyTorch reference of the model's layers: tests/reference/modules/<case>.safetensors.

Run with Debian's PyTorch:  /usr/bin/python3 tests/reference/make_model_reference.py
Each case builds a small torch.nn module (seeded from its name), runs it forward on "x" in
training or eval mode, and backward from a random upstream gradient "grad_out". Saved, all F32:
  x, out, grad_out, grad_x
  state.<key>      the module's state_dict before the forward, under its real key names
  grad.<key>       the gradient of sum(out * grad_out) with respect to each parameter
  state_out.<key>  each buffer after the forward (batch norm's running statistics, counter)
num_batches_tracked (int64 in PyTorch) is saved as F32 like everything else. __metadata__ holds
"op": "module", "module": the module's repr and "training". The files are written by
make_reference.py's save(), which writes the safetensors format by hand.
The pix2vox_* cases (model_case()) have several inputs and outputs: each input <in> is saved with
grad_<in>, each output <out> with its random upstream gradient grad_<out>; see README.md.
nvs_model_tiny is one training step of the whole model (nvs_torch.NvsModel) at a tiny config,
saved with its images, voxels, p, reconstructions, loss and every gradient; see README.md.
The torch modules are nvs_torch.py's, shared with bench/torch_train_step.py.
"""
import json
import os
import sys

import torch
import torch.nn as nn

from make_reference import HERE, distinct, hash_seed, save, away_from
from nvs_torch import Decoder, MergerScores, NvsModel, Refiner, fuse, weighted_bce

OUT = "modules"  # under tests/reference


def randomise_batchnorms(module):
    """Affine parameters and running statistics away from their 1 / 0 defaults, so that a
    layer that ignored any of them could not pass."""
    for m in module.modules():
        if isinstance(m, (nn.BatchNorm2d, nn.BatchNorm3d)):
            c = m.num_features
            with torch.no_grad():
                m.weight.copy_(torch.rand(c) + 0.5)
                m.bias.copy_(torch.randn(c) * 0.5)
                m.running_mean.copy_(torch.randn(c) * 0.2)
                m.running_var.copy_(torch.rand(c) + 0.5)


def case(name, make, x, training=True):
    """make() builds the module after the seed is set; x is a function of nothing giving the input."""
    torch.manual_seed(hash_seed(name))
    module = make()
    randomise_batchnorms(module)
    module.train(training)
    x = x().detach().requires_grad_(True)
    tensors = {"state." + k: v.clone() for k, v in module.state_dict().items()}
    out = module(x)
    grad_out = torch.randn(out.shape)
    (out * grad_out).sum().backward()
    tensors.update({"x": x, "out": out, "grad_out": grad_out, "grad_x": x.grad})
    for k, p in module.named_parameters():
        tensors["grad." + k] = p.grad
    for k, b in module.named_buffers():
        tensors["state_out." + k] = b
    save(os.path.join(OUT, name), tensors,
         {"generator": "tests/reference/make_model_reference.py", "op": "module", "module": repr(module).replace("\n", " "),
          "training": int(training)})


def away_from_zero(*shape, scale=2.0):
    sample = lambda s: torch.randn(s) * scale
    return away_from(sample(shape), [0.0], 1e-3, sample)


def kink_gaps(module, run):
    """Runs run() with hooks on module's ReLUs, LeakyReLUs and max-pools, and returns the
    smallest |input| at an activation and the smallest gap between the two largest values of a
    pooling window: how far the data stays from where rounding could change a branch. Also
    counts the activation inputs and pooling windows within KINK_GAP of a branch ("*_near")
    out of all of them ("*_total")."""
    gaps = {"activation": float("inf"), "pool": float("inf")}
    counts = dict.fromkeys(("activation_near", "activation_total", "pool_near", "pool_total"), 0)

    def act(m, inp, out):
        x = inp[0].detach().abs()
        gaps["activation"] = min(gaps["activation"], x.min().item())
        counts["activation_near"] += int((x < KINK_GAP).sum())
        counts["activation_total"] += x.numel()

    def pool(m, inp, out):
        k = m.kernel_size
        x = inp[0].detach()
        w = x.unfold(2, k, k).unfold(3, k, k).unfold(4, k, k).reshape(*x.shape[:2], -1, k ** 3)
        top = w.topk(2, dim=-1).values
        gap = top[..., 0] - top[..., 1]
        gaps["pool"] = min(gaps["pool"], gap.min().item())
        counts["pool_near"] += int((gap < KINK_GAP).sum())
        counts["pool_total"] += gap.numel()

    hooks = []
    for m in module.modules():
        if isinstance(m, (nn.ReLU, nn.LeakyReLU)):
            hooks.append(m.register_forward_hook(act))
        elif isinstance(m, nn.MaxPool3d):
            hooks.append(m.register_forward_hook(pool))
    result = run()
    for h in hooks:
        h.remove()
    gaps.update(counts)
    return result, gaps


KINK_GAP = 1e-5


def model_case(name, make, inputs, forward, upstream, training=True, metadata=None):
    """Like case(), for a module with several inputs and outputs. inputs: (name, function of
    nothing) pairs, drawn in that order after the module; forward(module, **inputs) gives a dict
    of outputs; each output named in upstream gets a random normal gradient "grad_<output>" (drawn
    in upstream's order) and the loss is the sum of sum(output * grad_<output>). Saves the
    inputs, every output, grad_<input>, state.*, grad.* and state_out.* as case() does.
    The seed is hash_seed(name); should an activation's input come within KINK_GAP of its kink,
    or a pooling window's two largest values within KINK_GAP of each other, the case draws
    again from hash_seed(name + "#1"), "#2", ... (metadata "attempt")."""
    for attempt in range(100):
        torch.manual_seed(hash_seed(name if attempt == 0 else f"{name}#{attempt}"))
        module = make()
        randomise_batchnorms(module)
        module.train(training)
        leaves = {k: f().detach().requires_grad_(True) for k, f in inputs}
        tensors = {"state." + k: v.clone() for k, v in module.state_dict().items()}
        outs, gaps = kink_gaps(module, lambda: forward(module, **leaves))
        if min(gaps["activation"], gaps["pool"]) >= KINK_GAP:
            break
    else:
        raise RuntimeError(f"{name}: no draw clear of the kinks")
    loss = 0
    for k in upstream:
        g = torch.randn(outs[k].shape)
        tensors["grad_" + k] = g
        loss = loss + (outs[k] * g).sum()
    loss.backward()
    tensors.update(leaves)
    tensors.update(outs)
    for k, v in leaves.items():
        tensors["grad_" + k] = v.grad
    for k, p in module.named_parameters():
        tensors["grad." + k] = p.grad
    for k, b in module.named_buffers():
        tensors["state_out." + k] = b
    meta = {"generator": "tests/reference/make_model_reference.py", "op": "module",
            "module": repr(module).replace("\n", " "), "training": int(training), "attempt": attempt,
            "min_activation_input": f"{gaps['activation']:.3g}"}
    if gaps["pool"] != float("inf"):
        meta["min_pool_gap"] = f"{gaps['pool']:.3g}"
    meta.update(metadata or {})
    save(os.path.join(OUT, name), tensors, meta)
    print(f"  {name}: attempt {attempt}, smallest |activation input| {gaps['activation']:.3g}, "
          f"pool gap {gaps['pool']:.3g}", file=sys.stderr)


DECODER_WIDTHS = (16, 8, 4, 2, 2)
MERGER_WIDTHS = (5, 4, 2, 1)
MERGER_PAIRS = ((0, 0), (0, 1), (0, 2))
REFINER_WIDTHS, REFINER_HIDDEN = (1, 2, 4, 8), 16


def pix2vox():
    c0 = DECODER_WIDTHS[0]
    model_case("pix2vox_decoder", lambda: Decoder(DECODER_WIDTHS),
               [("x", lambda: torch.randn(1, c0 // 2, 4, 4))],  # one view: [1, c0/2, 4, 4] = [1, c0, 2, 2, 2]
               lambda m, x: m(x), ["raw", "coarse"],
               metadata={"widths": ",".join(map(str, DECODER_WIDTHS))})

    def merger(m, x, coarse):
        scores = m(x)
        return {"scores": scores, "fused": fuse(scores, coarse, MERGER_PAIRS)}

    views, size = 3, 6
    inside = lambda s: torch.rand(s)
    model_case("pix2vox_merger", lambda: MergerScores(MERGER_WIDTHS),
               [("x", lambda: torch.randn(views, MERGER_WIDTHS[0], size, size, size)),
                ("coarse", lambda: away_from(inside((views, 1, size, size, size)), [0.0, 1.0], 1e-3, inside))],
               merger, ["fused"],
               metadata={"widths": ",".join(map(str, MERGER_WIDTHS)),
                         "pairs": ";".join(f"{b},{c}" for b, c in MERGER_PAIRS)})

    model_case("pix2vox_refiner", lambda: Refiner(REFINER_WIDTHS, REFINER_HIDDEN),
               [("x", lambda: away_from(inside((1, 1, 32, 32, 32)), [0.0, 1.0], 1e-3, inside))],
               lambda m, x: m(x), ["out"],
               metadata={"widths": ",".join(map(str, REFINER_WIDTHS)), "hidden": str(REFINER_HIDDEN)})


# ---- The whole 3D-NVS model (trainer/model/nvs_model.hpp) at a tiny config ---------------
# The preset structure with one pooled ReLU stage with batch norm and one ELU stage without
# (32 -> 16 px), the padded head (16 -> 16 -> 16, MaxPool 2 -> 8), two encoder channels (the
# decoder's 16 x 2^3), 3 views; written into the file's metadata for model::from_json.
NVS_TINY = {
    "mode": "3d-nvs", "image_size": 32, "views": 3, "voxel_dim": 32,
    "trunk": {"stages": [{"channels": [4], "batch_norm": True, "activation": "relu", "pool": True},
                         {"channels": [4], "batch_norm": False, "activation": "elu", "pool": False}],
              "head_channels": 8, "head_padding": 1, "head_pool": 2, "encoder_channels": 2},
    "nvs_head": {"channels": 4, "fc_hidden": 8},
    "decoder": {"channels": [8, 4, 2, 2]},
    "fusion": {"channels": [4, 2, 1]},
    "refiner": {"channels": [2, 4, 8], "fc_hidden": 16},
    "training": {"batch": 2, "epochs": 1, "seed": 0, "log_every": 1, "frozen_trunk_layers": 0,
                 "optimizer": {"lr": 1e-4, "beta1": 0.9, "beta2": 0.999, "eps": 1e-8, "weight_decay": 0,
                               "max_grad_norm": 0}},
}
NVS_TINY_BASE = (2, 0)  # per sample of the batch of 2


def nvs_model_tiny():
    """One training step of the whole model: forward in training mode, backward of the weighted
    loss. PyTorch's default initialisation with randomised batch norms. With some 10^6
    activation inputs, some always lie within KINK_GAP of a kink: the draw is not repeated, the
    metadata counts them, and the test's tolerances allow for them."""
    name = "nvs_model_tiny"
    torch.manual_seed(hash_seed(name))
    model = NvsModel(NVS_TINY)
    randomise_batchnorms(model)
    model.train()
    B, V, H = len(NVS_TINY_BASE), NVS_TINY["views"], NVS_TINY["image_size"]
    images = torch.rand(B, V, 3, H, H) * 2 - 1
    voxels = torch.bernoulli(torch.full((B, NVS_TINY["voxel_dim"] ** 3), 0.3))
    tensors = {"state." + k: v.clone() for k, v in model.state_dict().items()}
    (p, v), gaps = kink_gaps(model, lambda: model(images, NVS_TINY_BASE))
    loss = weighted_bce(p, v, voxels)
    loss.backward()
    tensors.update({"images": images, "voxels": voxels, "p": p, "reconstructions": v, "loss": loss.reshape(1)})
    for k, q in model.named_parameters():
        tensors["grad." + k] = q.grad
    for k, b in model.named_buffers():
        tensors["state_out." + k] = b
    meta = {"generator": "tests/reference/make_model_reference.py", "op": "nvs_model", "training": 1,
            "config": json.dumps(NVS_TINY, sort_keys=True), "base": ",".join(map(str, NVS_TINY_BASE)),
            "parameters": sum(q.numel() for q in model.parameters()),
            "min_activation_input": f"{gaps['activation']:.3g}", "min_pool_gap": f"{gaps['pool']:.3g}"}
    meta.update({k: gaps[k] for k in ("activation_near", "activation_total", "pool_near", "pool_total")})
    save(os.path.join(OUT, name), tensors, meta)
    print(f"  {name}: loss {loss.item():.6f}, {meta['parameters']} parameters, activation inputs within {KINK_GAP} of 0: "
          f"{gaps['activation_near']} of {gaps['activation_total']}, pool windows: {gaps['pool_near']} of {gaps['pool_total']}",
          file=sys.stderr)


def main():
    torch.set_num_threads(1)  # one summation order, run to run
    torch.use_deterministic_algorithms(True)
    os.makedirs(os.path.join(HERE, OUT), exist_ok=True)

    case("conv2d", lambda: nn.Conv2d(3, 5, 3, padding=1), lambda: torch.randn(2, 3, 9, 7))
    case("conv3d", lambda: nn.Conv3d(3, 4, 3, padding=1), lambda: torch.randn(2, 3, 6, 5, 7))
    case("conv_transpose3d", lambda: nn.ConvTranspose3d(4, 3, 4, stride=2, padding=1, bias=False),
         lambda: torch.randn(2, 4, 3, 3, 3))
    case("linear", lambda: nn.Linear(7, 3), lambda: torch.randn(5, 7))
    for training in (True, False):
        mode = "train" if training else "eval"
        case("batchnorm3d_leaky_" + mode, lambda: nn.Sequential(nn.BatchNorm3d(4), nn.LeakyReLU(0.2)),
             lambda: torch.randn(2, 4, 3, 4, 5) * 1.5 + 0.3, training)
        case("batchnorm2d_elu_" + mode, lambda: nn.Sequential(nn.BatchNorm2d(3), nn.ELU()),
             lambda: torch.randn(4, 3, 5, 5) * 1.5 + 0.3, training)
    case("maxpool2d", lambda: nn.MaxPool2d(3), lambda: distinct((2, 3, 9, 11)))
    case("maxpool3d", lambda: nn.MaxPool3d(2), lambda: distinct((2, 3, 6, 6, 6)))
    case("relu", lambda: nn.ReLU(), lambda: away_from_zero(2, 3, 4, 5))
    case("leaky_relu", lambda: nn.LeakyReLU(0.2), lambda: away_from_zero(2, 3, 4, 5))
    case("elu", lambda: nn.ELU(), lambda: away_from_zero(2, 3, 4, 5))
    case("sigmoid", lambda: nn.Sigmoid(), lambda: away_from_zero(2, 3, 4, 5))
    uniform = lambda s: torch.rand(s) * 2 - 0.5  # inputs 1e-3 clear of the kinks at 0 and 1
    case("hardtanh01", lambda: nn.Hardtanh(0.0, 1.0), lambda: away_from(uniform((2, 3, 4, 5)), [0.0, 1.0], 1e-3, uniform))
    # A refiner-like stack: nested Sequentials, a fused-activation index gap, both conv kinds.
    case("sequential", lambda: nn.Sequential(
        nn.Sequential(nn.Conv3d(2, 4, 3, padding=1), nn.BatchNorm3d(4), nn.LeakyReLU(0.2), nn.MaxPool3d(2)),
        nn.Sequential(nn.ConvTranspose3d(4, 2, 4, stride=2, padding=1, bias=False), nn.BatchNorm3d(2), nn.ReLU()),
        nn.Conv3d(2, 1, 1), nn.Sigmoid()), lambda: torch.randn(2, 2, 6, 6, 6))
    pix2vox()
    nvs_model_tiny()

    folder = os.path.join(HERE, OUT)
    total = sum(os.path.getsize(os.path.join(folder, f)) for f in os.listdir(folder) if f.endswith(".safetensors"))
    print(f"total {total} bytes, torch {torch.__version__}", file=sys.stderr)


if __name__ == "__main__":
    main()
