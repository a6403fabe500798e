#!/usr/bin/python3
"""Converts torchvision's VGG16-bn into the trunk file `nvs train --init-trunk` reads.

  /usr/bin/python3 scripts/convert_vgg16.py --state-dict vgg16_bn-6c64b313.pth --out vgg16_bn.safetensors
  /usr/bin/python3 scripts/convert_vgg16.py --random 0 --out random_vgg16_bn.safetensors

--state-dict: a vgg16_bn state dict you already have (torchvision's IMAGENET1K_V1 file, the
whole model's or its `features` alone); --random SEED: torchvision's own initialisation, to try
the path without weights. Nothing is downloaded: the model is built with weights=None.

Writes the first --layers modules of `features` (27: the paper's trunk, conv1_1 .. conv4_1 and
its batch norm and ReLU) under torchvision's names, features.N.weight / .bias / .running_mean /
.running_var as F32 and features.N.num_batches_tracked as an I64 scalar, as PyTorch keeps them.
__metadata__ names the source. The safetensors format is written by safetensors_writer.py: the
Python package is not needed. Needs Debian's python3-torch and python3-torchvision.
"""
import argparse
import hashlib
import os
import sys

import torch
import torchvision

from safetensors_writer import write_safetensors

def sha256(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def load_state_dict(model, path):
    """Loads the whole model's state dict, or that of `features` alone; a key missing, unexpected
    or of another shape refuses the file, so that another architecture is not half-loaded."""
    try:
        sd = torch.load(path, map_location="cpu")
    except Exception as e:  # unreadable, or not a torch file: one line, not a traceback
        sys.exit(f"convert_vgg16: {path}: cannot be read by torch.load: {type(e).__name__}: {e}")
    if isinstance(sd, dict) and "state_dict" in sd and isinstance(sd["state_dict"], dict):
        sd = sd["state_dict"]
    if not isinstance(sd, dict):
        sys.exit(f"convert_vgg16: {path}: not a state dict (a {type(sd).__name__})")
    whole = any(k.startswith("features.") for k in sd)
    target = model if whole else model.features
    try:
        missing, unexpected = target.load_state_dict(sd, strict=False)
    except RuntimeError as e:  # shapes that differ: name the first
        mismatches = " ".join(str(e).split()).split("size mismatch for ")[1:] or [str(e)]
        more = f" (and {len(mismatches) - 1} more)" if len(mismatches) > 1 else ""
        sys.exit(f"convert_vgg16: {path}: not a torchvision vgg16_bn state dict: {mismatches[0].rstrip('. ')}{more}")
    if missing or unexpected:
        problems = [f"{len(missing)} keys missing (first {missing[0]})"] if missing else []
        problems += [f"{len(unexpected)} unexpected (first {unexpected[0]})"] if unexpected else []
        sys.exit(f"convert_vgg16: {path}: not a torchvision vgg16_bn state dict: {', '.join(problems)}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    src = ap.add_mutually_exclusive_group(required=True)
    src.add_argument("--state-dict", metavar="FILE.pth", help="a torchvision vgg16_bn state dict")
    src.add_argument("--random", metavar="SEED", type=int, help="torchvision's random initialisation under this seed")
    ap.add_argument("--layers", type=int, default=27, help="how many modules of `features` to keep (default 27, the paper's trunk)")
    ap.add_argument("--out", required=True, metavar="FILE.safetensors")
    a = ap.parse_args()

    if a.random is not None:
        torch.manual_seed(a.random)
    model = torchvision.models.vgg16_bn(weights=None)
    total = len(model.features)
    if not 1 <= a.layers <= total:
        sys.exit(f"convert_vgg16: --layers {a.layers}: vgg16_bn's features has modules 0 .. {total - 1}")
    if a.state_dict:
        load_state_dict(model, a.state_dict)
        source = f"torchvision vgg16_bn state dict {os.path.basename(a.state_dict)} (sha256 {sha256(a.state_dict)})"
    else:
        source = f"torchvision vgg16_bn random initialisation, torch.manual_seed({a.random})"

    kept = model.features[: a.layers]
    tensors = {f"features.{k}": v for k, v in kept.state_dict().items()}
    metadata = {
        "generator": "scripts/convert_vgg16.py",
        "source": source,
        "architecture": f"vgg16_bn features[:{a.layers}]",
        "modules": " ".join(type(m).__name__ for m in kept),
        "torch": torch.__version__,
        "torchvision": torchvision.__version__,
    }
    write_safetensors(a.out, tensors, metadata)
    print(f"{a.out}: {len(tensors)} tensors of vgg16_bn features[:{a.layers}], {os.path.getsize(a.out)} bytes; {source}")


if __name__ == "__main__":
    main()
