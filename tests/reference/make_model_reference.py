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
"""
import os
import sys

import torch
import torch.nn as nn

from make_reference import HERE, distinct, hash_seed, save, away_from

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


# ---- Pix2Vox's decoder, merger and refiner (hzxie/Pix2Vox models/*.py), at tiny widths ------
# TCONV_USE_BIAS = False, LEAKY_VALUE = 0.2. The widths are parameters, as on the C++ side.


def tconv_bn_relu(cin, cout):
    return nn.Sequential(nn.ConvTranspose3d(cin, cout, kernel_size=4, stride=2, padding=1, bias=False),
                         nn.BatchNorm3d(cout), nn.ReLU())


class Decoder(nn.Module):
    """widths[0] channels at 2^3, one ConvTranspose3d k4 s2 p1 + BN + ReLU per further width
    (four of them: 2^3 -> 32^3), then ConvTranspose3d k1 + sigmoid: the coarse volume."""

    def __init__(self, widths):
        super().__init__()
        self.c0 = widths[0]
        for i in range(1, len(widths)):
            self.add_module(f"layer{i}", tconv_bn_relu(widths[i - 1], widths[i]))
        self.add_module(f"layer{len(widths)}", nn.Sequential(
            nn.ConvTranspose3d(widths[-1], 1, kernel_size=1, bias=False), nn.Sigmoid()))

    def forward(self, x):
        layers = list(self.children())
        v = x.view(-1, self.c0, 2, 2, 2)
        for layer in layers[:-1]:
            v = layer(v)
        coarse = layers[-1](v)
        return {"raw": torch.cat((v, coarse), dim=1), "coarse": coarse}


class MergerScores(nn.Module):
    """The merger's per-view score network: Conv3d k3 p1 + BN + LeakyReLU(0.2) per width."""

    def __init__(self, widths):
        super().__init__()
        for i in range(1, len(widths)):
            self.add_module(f"layer{i}", nn.Sequential(
                nn.Conv3d(widths[i - 1], widths[i], kernel_size=3, padding=1),
                nn.BatchNorm3d(widths[i]), nn.LeakyReLU(0.2)))

    def forward(self, raw):
        for layer in self.children():
            raw = layer(raw)
        return raw


def fuse(scores, coarse, pairs):
    """3D-NVS's fusion of view pairs (DESIGN.md section 5, Pix2Vox's merger on two views): per
    pair, softmax of the two score maps across the views, weighted sum of the two coarse
    volumes, clamp to [0, 1]."""
    fused = []
    for b, c in pairs:
        w = torch.softmax(torch.stack((scores[b], scores[c])), dim=0)
        fused.append(torch.clamp(w[0] * coarse[b] + w[1] * coarse[c], min=0, max=1))
    return torch.stack(fused)


class Refiner(nn.Module):
    """Pix2Vox's refiner: widths (1, c1, c2, c3) down (Conv3d k4 p2 + BN + LeakyReLU(0.2) +
    MaxPool3d 2, 32^3 -> 4^3), Linear c3*4^3 -> hidden -> c3*4^3 (+ ReLU each), up with skips."""

    def __init__(self, widths, hidden, size=32):
        super().__init__()
        c = widths
        self.least = size // 8
        self.flat = c[3] * self.least ** 3
        down = lambda a, b: nn.Sequential(nn.Conv3d(a, b, kernel_size=4, padding=2), nn.BatchNorm3d(b),
                                          nn.LeakyReLU(0.2), nn.MaxPool3d(kernel_size=2))
        self.layer1, self.layer2, self.layer3 = down(c[0], c[1]), down(c[1], c[2]), down(c[2], c[3])
        self.layer4 = nn.Sequential(nn.Linear(self.flat, hidden), nn.ReLU())
        self.layer5 = nn.Sequential(nn.Linear(hidden, self.flat), nn.ReLU())
        self.layer6 = tconv_bn_relu(c[3], c[2])
        self.layer7 = tconv_bn_relu(c[2], c[1])
        self.layer8 = nn.Sequential(nn.ConvTranspose3d(c[1], c[0], kernel_size=4, stride=2, padding=1, bias=False),
                                    nn.Sigmoid())

    def forward(self, v32l):
        v16l = self.layer1(v32l)
        v8l = self.layer2(v16l)
        v4l = self.layer3(v8l)
        f = self.layer5(self.layer4(v4l.view(-1, self.flat)))
        v4r = v4l + f.view(v4l.shape)
        v8r = v8l + self.layer6(v4r)
        v16r = v16l + self.layer7(v8r)
        return {"out": (v32l + self.layer8(v16r)) * 0.5}


def kink_gaps(module, run):
    """Runs run() with hooks on module's ReLUs, LeakyReLUs and max-pools, and returns the
    smallest |input| at an activation and the smallest gap between the two largest values of a
    pooling window: how far the data stays from where rounding could change a branch."""
    gaps = {"activation": float("inf"), "pool": float("inf")}

    def act(m, inp, out):
        gaps["activation"] = min(gaps["activation"], inp[0].detach().abs().min().item())

    def pool(m, inp, out):
        k = m.kernel_size
        x = inp[0].detach()
        w = x.unfold(2, k, k).unfold(3, k, k).unfold(4, k, k).reshape(*x.shape[:2], -1, k ** 3)
        top = w.topk(2, dim=-1).values
        gaps["pool"] = min(gaps["pool"], (top[..., 0] - top[..., 1]).min().item())

    hooks = []
    for m in module.modules():
        if isinstance(m, (nn.ReLU, nn.LeakyReLU)):
            hooks.append(m.register_forward_hook(act))
        elif isinstance(m, nn.MaxPool3d):
            hooks.append(m.register_forward_hook(pool))
    result = run()
    for h in hooks:
        h.remove()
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
        if min(gaps.values()) >= KINK_GAP:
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

    folder = os.path.join(HERE, OUT)
    total = sum(os.path.getsize(os.path.join(folder, f)) for f in os.listdir(folder) if f.endswith(".safetensors"))
    print(f"total {total} bytes, torch {torch.__version__}", file=sys.stderr)


if __name__ == "__main__":
    main()
