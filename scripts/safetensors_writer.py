"""The safetensors format written by hand (struct + json), so that the Python package is not
needed: the reference generators (tests/reference/) and the converters (scripts/) share it.
F32 and I64 tensors; the header's keys sorted, the data 8-aligned; written to a temporary file
and renamed, so that a reader never sees half of one."""
import json
import os
import struct

import torch

DTYPES = {torch.float32: ("F32", "<f4"), torch.int64: ("I64", "<i8")}


def write_safetensors(path, tensors, metadata):
    """tensors: name -> torch tensor (floating point stored as F32, int64 as I64);
    metadata: name -> string."""
    header, blobs, offset = {}, [], 0
    for key in sorted(tensors):
        t = tensors[key].detach().contiguous().cpu()
        if t.is_floating_point():
            t = t.to(torch.float32)
        dtype, numpy_type = DTYPES[t.dtype]
        data = t.numpy().astype(numpy_type).tobytes()
        header[key] = {"dtype": dtype, "shape": list(t.shape), "data_offsets": [offset, offset + len(data)]}
        blobs.append(data)
        offset += len(data)
    header["__metadata__"] = metadata
    text = json.dumps(header, separators=(",", ":"), sort_keys=True).encode()
    text += b" " * (-len(text) % 8)  # the data starts 8-aligned
    tmp = path + ".tmp"
    with open(tmp, "wb") as f:
        f.write(struct.pack("<Q", len(text)))
        f.write(text)
        for b in blobs:
            f.write(b)
    os.replace(tmp, path)
