#!/usr/bin/python3
"""Writes the PyTorch reference tensors in this directory: one safetensors file per case.

Run with Debian's PyTorch:  /usr/bin/python3 tests/reference/make_reference.py
Each case seeds torch afresh, computes in float32 with PyTorch's defaults on one CPU thread,
and saves every tensor as F32. "out" is the forward result, "grad_out" a random upstream
gradient, and "grad_<name>" the gradient of sum(out * grad_out) with respect to <name>.
The file's __metadata__ holds "op" and the op's parameters as strings; a single number for a
spatial parameter (stride, padding, ...) applies to every spatial dimension.
The safetensors format is written by scripts/safetensors_writer.py: the Python package is not used.
"""
import os
import sys

import torch
import torch.nn.functional as F

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "scripts"))
from safetensors_writer import write_safetensors  # noqa: E402


def save(name, tensors, metadata):
    """Every tensor as F32 (counters included), the generator and torch version in the metadata."""
    meta = {"generator": "tests/reference/make_reference.py", "torch": torch.__version__}
    meta.update({k: str(v) for k, v in metadata.items()})
    path = os.path.join(HERE, name + ".safetensors")
    write_safetensors(path, {k: t.detach().to(torch.float32) for k, t in tensors.items()}, meta)
    print(f"{name}.safetensors  {os.path.getsize(path)} bytes")


def leaf(t):
    return t.detach().clone().requires_grad_(True)


def away_from(x, points, gap, sample):
    """Resamples the entries of x within `gap` of any of `points` until none are."""
    while True:
        bad = torch.zeros_like(x, dtype=torch.bool)
        for p in points:
            bad |= (x - p).abs() < gap
        if not bad.any():
            return x
        x = torch.where(bad, sample(x.shape), x)


def distinct(shape, lo=-3.0, hi=3.0):
    """Distinct values (a shuffled linspace), so that max-pooling has one argmax per window."""
    n = 1
    for d in shape:
        n *= d
    return torch.linspace(lo, hi, n)[torch.randperm(n)].reshape(shape)


def with_grads(name, inputs, forward, metadata, extra=None):
    """inputs: name -> tensor (all differentiable). Saves inputs, out, grad_out, grad_<name>."""
    leaves = {k: leaf(v) for k, v in inputs.items()}
    out = forward(**leaves)
    grad_out = torch.randn(out.shape)
    (out * grad_out).sum().backward()
    tensors = {k: v for k, v in leaves.items()}
    tensors["out"] = out
    tensors["grad_out"] = grad_out
    for k, v in leaves.items():
        tensors["grad_" + k] = v.grad
    if extra:
        tensors.update(extra)
    save(name, tensors, metadata)


def weight(*shape, fan_in):
    return torch.randn(*shape) / fan_in ** 0.5


# ---- convolutions ------------------------------------------------------------------------

def conv(name, dims, x_shape, w_shape, bias, stride=1, padding=0, dilation=1):
    torch.manual_seed(hash_seed(name))
    fan_in = w_shape[1] * prod(w_shape[2:])
    inputs = {"x": torch.randn(*x_shape), "weight": weight(*w_shape, fan_in=fan_in)}
    if bias:
        inputs["bias"] = torch.randn(w_shape[0]) * 0.5
    fn = F.conv2d if dims == 2 else F.conv3d
    with_grads(name, inputs,
               lambda x, weight, bias=None: fn(x, weight, bias, stride=stride, padding=padding, dilation=dilation),
               {"op": f"conv{dims}d", "kernel": w_shape[2], "stride": stride, "padding": padding,
                "dilation": dilation, "groups": 1, "bias": int(bias)})


def conv_transpose3d(name, x_shape, w_shape, bias, stride=1, padding=0, output_padding=0):
    torch.manual_seed(hash_seed(name))
    fan_in = w_shape[0] * prod(w_shape[2:])
    inputs = {"x": torch.randn(*x_shape), "weight": weight(*w_shape, fan_in=fan_in)}
    if bias:
        inputs["bias"] = torch.randn(w_shape[1]) * 0.5
    with_grads(name, inputs,
               lambda x, weight, bias=None: F.conv_transpose3d(x, weight, bias, stride=stride, padding=padding,
                                                               output_padding=output_padding),
               {"op": "conv_transpose3d", "kernel": w_shape[2], "stride": stride, "padding": padding,
                "output_padding": output_padding, "dilation": 1, "groups": 1, "bias": int(bias),
                "weight_layout": "in,out,k..."})


def prod(xs):
    n = 1
    for x in xs:
        n *= x
    return n


def hash_seed(name):
    """A fixed seed per case that does not depend on the order the cases run in."""
    h = 0
    for c in name.encode():
        h = (h * 131 + c) % 2_147_483_647
    return h


# ---- the cases ---------------------------------------------------------------------------

def convolutions():
    conv("conv2d_k3s1p1", 2, (2, 3, 9, 7), (5, 3, 3, 3), True, stride=1, padding=1)
    conv("conv2d_k3s2p1", 2, (2, 4, 9, 8), (6, 4, 3, 3), True, stride=2, padding=1)
    conv("conv2d_k3p2d2_nobias", 2, (1, 3, 10, 10), (4, 3, 3, 3), False, padding=2, dilation=2)
    conv("conv2d_k1", 2, (3, 8, 5, 5), (4, 8, 1, 1), True)
    conv("conv3d_k3p1", 3, (2, 3, 6, 5, 7), (4, 3, 3, 3, 3), True, padding=1)
    conv("conv3d_k4p2", 3, (1, 2, 8, 8, 8), (3, 2, 4, 4, 4), True, padding=2)
    conv_transpose3d("conv_transpose3d_k4s2p1_nobias", (2, 4, 3, 3, 3), (4, 3, 4, 4, 4), False, stride=2, padding=1)
    conv_transpose3d("conv_transpose3d_k1", (2, 8, 4, 4, 4), (8, 1, 1, 1, 1), True)
    conv_transpose3d("conv_transpose3d_k3s2p1op1", (1, 3, 3, 4, 2), (3, 2, 3, 3, 3), True, stride=2, padding=1,
                     output_padding=1)


def linear():
    torch.manual_seed(hash_seed("linear"))
    with_grads("linear", {"x": torch.randn(5, 7), "weight": weight(3, 7, fan_in=7), "bias": torch.randn(3) * 0.5},
               lambda x, weight, bias: F.linear(x, weight, bias), {"op": "linear", "bias": 1})


def pools():
    def pool(name, dims, shape, kernel, stride=None, padding=0):
        torch.manual_seed(hash_seed(name))
        fn = F.max_pool2d if dims == 2 else F.max_pool3d
        s = kernel if stride is None else stride
        with_grads(name, {"x": distinct(shape)}, lambda x: fn(x, kernel, stride=s, padding=padding),
                   {"op": f"maxpool{dims}d", "kernel": kernel, "stride": s, "padding": padding, "dilation": 1,
                    "ceil_mode": 0})

    pool("maxpool2d_k3", 2, (2, 3, 9, 11), 3)
    pool("maxpool2d_k2s2p1", 2, (2, 2, 7, 6), 2, stride=2, padding=1)
    pool("maxpool3d_k2", 3, (2, 3, 6, 6, 6), 2)
    pool("maxpool2d_k2", 2, (2, 3, 9, 6), 2)  # the trunk's MaxPool2d(2), an odd side floored


def batchnorms():
    def bn(name, shape, training):
        torch.manual_seed(hash_seed(name))
        c = shape[1]
        x = torch.randn(*shape) * 1.5 + 0.3
        w = torch.rand(c) + 0.5
        b = torch.randn(c) * 0.5
        running_mean = torch.randn(c) * 0.2
        running_var = torch.rand(c) + 0.5
        rm, rv = running_mean.clone(), running_var.clone()  # F.batch_norm updates these in place
        extra = {"running_mean": running_mean, "running_var": running_var}
        if training:
            extra.update({"running_mean_out": rm, "running_var_out": rv})
        with_grads(name, {"x": x, "weight": w, "bias": b},
                   lambda x, weight, bias: F.batch_norm(x, rm, rv, weight, bias, training=training, momentum=0.1,
                                                        eps=1e-5),
                   {"op": f"batchnorm{len(shape) - 2}d", "training": int(training), "momentum": 0.1, "eps": 1e-5},
                   extra=extra)

    bn("batchnorm2d_train", (4, 3, 5, 5), True)
    bn("batchnorm2d_eval", (4, 3, 5, 5), False)
    bn("batchnorm3d_train", (2, 4, 3, 4, 5), True)
    bn("batchnorm3d_eval", (2, 4, 3, 4, 5), False)


def activations():
    cases = [
        ("relu", lambda x: F.relu(x), {}),
        ("elu", lambda x: F.elu(x, alpha=1.0), {"alpha": 1.0}),
        ("leaky_relu", lambda x: F.leaky_relu(x, negative_slope=0.2), {"negative_slope": 0.2}),
        ("sigmoid", lambda x: torch.sigmoid(x), {}),
    ]
    for name, fn, params in cases:
        torch.manual_seed(hash_seed(name))
        x = away_from(torch.randn(3, 50) * 2, [0.0], 1e-3, lambda s: torch.randn(s) * 2)
        with_grads(name, {"x": x}, fn, {"op": name, **params})

    for name, shape, dim in [("softmax_dim1", (3, 4, 5), 1), ("softmax_dim0", (6, 7), 0)]:
        torch.manual_seed(hash_seed(name))
        with_grads(name, {"x": torch.randn(*shape) * 2}, lambda x: torch.softmax(x, dim=dim),
                   {"op": "softmax", "dim": dim})

    torch.manual_seed(hash_seed("clamp01"))
    uniform = lambda s: torch.rand(s) * 2 - 0.5
    x = away_from(uniform((100,)), [0.0, 1.0], 1e-3, uniform)
    with_grads("clamp01", {"x": x}, lambda x: torch.clamp(x, 0.0, 1.0), {"op": "clamp", "min": 0.0, "max": 1.0})


def elementwise():
    torch.manual_seed(hash_seed("add"))
    with_grads("add", {"x": torch.randn(2, 3, 5), "y": torch.randn(2, 3, 5)}, lambda x, y: x + y, {"op": "add"})
    torch.manual_seed(hash_seed("scale"))
    with_grads("scale", {"x": torch.randn(41)}, lambda x: 0.5 * x, {"op": "scale", "factor": 0.5})
    # The decoder's concatenation of its last map and the coarse volume; the gradients of its
    # inputs are the slices of grad_out.
    torch.manual_seed(hash_seed("concat"))
    with_grads("concat", {"a": torch.randn(2, 3, 4, 5), "b": torch.randn(2, 1, 4, 5)}, lambda a, b: torch.cat([a, b], 1),
               {"op": "concat", "dim": 1})


def losses():
    torch.manual_seed(hash_seed("weighted_bce"))
    V = leaf(torch.rand(2, 3, 50) * 0.96 + 0.02)
    logits = torch.randn(2, 3)
    p = leaf(torch.softmax(logits, dim=1))
    t = torch.bernoulli(torch.full((2, 50), 0.5))
    eps = 1e-7
    r = torch.einsum("bk,bkn->bn", p, V).clamp(eps, 1 - eps)
    out = F.binary_cross_entropy(r, t).reshape(1)
    grad_out = torch.ones(1)
    (out * grad_out).sum().backward()
    save("weighted_bce", {"V": V, "p": p, "logits": logits, "t": t, "r": r, "out": out, "grad_out": grad_out,
                          "grad_V": V.grad, "grad_p": p.grad},
         {"op": "weighted_bce", "eps": "1e-7", "reduction": "mean",
          "formula": "r = clamp(einsum('bk,bkn->bn', p, V), eps, 1-eps); out = binary_cross_entropy(r, t)"})

    torch.manual_seed(hash_seed("bce"))
    r = leaf(torch.rand(2, 50) * 0.96 + 0.02)
    t = torch.bernoulli(torch.full((2, 50), 0.5))
    out = F.binary_cross_entropy(r, t).reshape(1)
    grad_out = torch.ones(1)
    (out * grad_out).sum().backward()
    save("bce", {"r": r, "t": t, "out": out, "grad_out": grad_out, "grad_r": r.grad},
         {"op": "bce", "reduction": "mean"})


def iou():
    torch.manual_seed(hash_seed("iou"))
    thresholds = torch.tensor([0.2, 0.3, 0.4, 0.5])
    # No prediction within 1e-6 of a threshold: pred >= th must not hinge on rounding.
    pred = away_from(torch.rand(2, 1000), thresholds.tolist(), 1e-6, torch.rand)
    target = torch.bernoulli(torch.full((2, 1000), 0.4))
    inter = torch.zeros(2, 4)
    union = torch.zeros(2, 4)
    for i, th in enumerate(thresholds):
        v = torch.ge(pred, th).float()  # as Pix2Vox: torch.ge(generated_volume, th)
        inter[:, i] = (v * target).sum(dim=1)
        union[:, i] = torch.ge(v + target, 1).float().sum(dim=1)
    save("iou", {"pred": pred, "target": target, "thresholds": thresholds, "intersection": inter, "union": union},
         {"op": "iou", "rule": "predicted = pred >= threshold; intersection = sum(predicted*target); "
                                "union = sum(predicted + target >= 1), per sample"})


def optimizers():
    steps = 3

    torch.manual_seed(hash_seed("adam"))
    param = torch.randn(50)
    grads = [torch.randn(50) for _ in range(steps)]
    p = param.clone().requires_grad_(True)
    opt = torch.optim.Adam([p], lr=1e-3, betas=(0.9, 0.999), eps=1e-8, weight_decay=0.01)
    for g in grads:
        p.grad = g.clone()
        opt.step()
    st = opt.state[p]
    save("adam", {"param": param, **{f"grad_{s}": g for s, g in enumerate(grads)}, "param_out": p,
                  "exp_avg_out": st["exp_avg"], "exp_avg_sq_out": st["exp_avg_sq"]},
         {"op": "adam", "lr": 1e-3, "beta1": 0.9, "beta2": 0.999, "eps": 1e-8, "weight_decay": 0.01,
          "steps": steps, "amsgrad": 0, "weight_decay_kind": "L2 (added to the gradient, not AdamW)"})

    torch.manual_seed(hash_seed("adam_clip"))
    a0, b0 = torch.randn(20), torch.randn(30)
    ga = [torch.randn(20) * 2 for _ in range(steps)]
    gb = [torch.randn(30) * 2 for _ in range(steps)]
    for s in range(steps):
        norm = torch.cat([ga[s], gb[s]]).norm()
        assert norm > 1, norm
    a, b = a0.clone().requires_grad_(True), b0.clone().requires_grad_(True)
    opt = torch.optim.Adam([a, b], lr=1e-2, betas=(0.9, 0.999), eps=1e-8, weight_decay=0)
    for s in range(steps):
        a.grad, b.grad = ga[s].clone(), gb[s].clone()
        torch.nn.utils.clip_grad_norm_([a, b], max_norm=1.0)
        opt.step()
    tensors = {"a": a0, "b": b0, "a_out": a, "b_out": b}
    for s in range(steps):
        tensors[f"grad_a_{s}"] = ga[s]
        tensors[f"grad_b_{s}"] = gb[s]
    save("adam_clip", tensors,
         {"op": "adam_clip", "max_norm": 1.0, "norm_type": 2, "clip_eps": 1e-6, "lr": 1e-2, "beta1": 0.9,
          "beta2": 0.999, "eps": 1e-8, "weight_decay": 0, "steps": steps,
          "clip_rule": "g *= min(1, max_norm / (global_l2_norm + 1e-6))"})

    torch.manual_seed(hash_seed("sgd"))
    param = torch.randn(50)
    grads = [torch.randn(50) for _ in range(steps)]
    p = param.clone().requires_grad_(True)
    opt = torch.optim.SGD([p], lr=0.1, momentum=0.9, weight_decay=0.001)
    for g in grads:
        p.grad = g.clone()
        opt.step()
    save("sgd", {"param": param, **{f"grad_{s}": g for s, g in enumerate(grads)}, "param_out": p,
                 "momentum_out": opt.state[p]["momentum_buffer"]},
         {"op": "sgd", "lr": 0.1, "momentum": 0.9, "weight_decay": 0.001, "dampening": 0, "nesterov": 0,
          "steps": steps})


def chain():
    torch.manual_seed(hash_seed("chain"))
    conv = torch.nn.Conv3d(2, 4, 3, padding=1, bias=True)
    bn = torch.nn.BatchNorm3d(4, momentum=0.1, eps=1e-5)
    with torch.no_grad():
        bn.weight.copy_(torch.rand(4) + 0.5)
        bn.bias.copy_(torch.randn(4) * 0.5)
    x = leaf(torch.randn(2, 2, 6, 6, 6))
    model = torch.nn.Sequential(conv, bn, torch.nn.LeakyReLU(0.2), torch.nn.MaxPool3d(2)).train()
    out = model(x)
    grad_out = torch.randn(out.shape)
    (out * grad_out).sum().backward()
    save("chain", {"x": x, "conv_weight": conv.weight, "conv_bias": conv.bias, "bn_weight": bn.weight,
                   "bn_bias": bn.bias, "out": out, "grad_out": grad_out, "grad_x": x.grad,
                   "grad_conv_weight": conv.weight.grad, "grad_conv_bias": conv.bias.grad,
                   "grad_bn_weight": bn.weight.grad, "grad_bn_bias": bn.bias.grad,
                   "bn_running_mean_out": bn.running_mean, "bn_running_var_out": bn.running_var},
         {"op": "chain",
          "layers": "conv3d(2->4, kernel 3, padding 1, bias) -> batchnorm3d(4, training) -> leaky_relu(0.2) "
                    "-> maxpool3d(2)",
          "conv_kernel": 3, "conv_padding": 1, "bn_momentum": 0.1, "bn_eps": 1e-5, "negative_slope": 0.2,
          "pool_kernel": 2, "bn_running_stats_before": "mean 0, var 1"})


def main():
    torch.set_num_threads(1)  # one summation order, run to run
    torch.use_deterministic_algorithms(True)
    convolutions()
    linear()
    pools()
    batchnorms()
    activations()
    elementwise()
    losses()
    iou()
    optimizers()
    chain()
    total = sum(os.path.getsize(os.path.join(HERE, f)) for f in os.listdir(HERE) if f.endswith(".safetensors"))
    print(f"total {total} bytes, torch {torch.__version__}", file=sys.stderr)


if __name__ == "__main__":
    main()
