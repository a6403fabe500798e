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

    folder = os.path.join(HERE, OUT)
    total = sum(os.path.getsize(os.path.join(folder, f)) for f in os.listdir(folder) if f.endswith(".safetensors"))
    print(f"total {total} bytes, torch {torch.__version__}", file=sys.stderr)


if __name__ == "__main__":
    main()
