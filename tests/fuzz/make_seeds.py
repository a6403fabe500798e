#!/usr/bin/env python3
"""Writes the fuzz targets' seed corpus (tests/fuzz/corpus/<target>/): small valid files of
each format, and a few near misses, so that libFuzzer starts from inputs that reach deep into
each reader. Run from anywhere: python3 tests/fuzz/make_seeds.py. Standard library only.
Inputs that a fuzz run found to crash or hang are added to the corpus by hand, named
crash-<what>; the suite replays the whole corpus (the fuzz_corpus.* tests, nvs-fuzz-replay)."""
import json, os, struct, zlib

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "corpus")

def put(target, name, data):
    os.makedirs(os.path.join(ROOT, target), exist_ok=True)
    if isinstance(data, str):
        data = data.encode()
    with open(os.path.join(ROOT, target, name), "wb") as f:
        f.write(data)

# binvox: header, then (value, count) byte pairs over dim^3 cells in x-z-y order.
def binvox(dim, runs):
    head = f"#binvox 1\ndim {dim} {dim} {dim}\ntranslate -0.5 -0.5 -0.5\nscale 1\ndata\n".encode()
    return head + bytes(b for r in runs for b in r)
put("binvox", "cube4", binvox(4, [(0, 21), (1, 2), (0, 2), (1, 2), (0, 37)]))
put("binvox", "full2", binvox(2, [(1, 8)]))
put("binvox", "short4", binvox(4, [(1, 200)]))  # runs past the grid: refused

# MATLAB Level 5: 128-byte header, then data elements (miMATRIX), optionally miCOMPRESSED.
def element(type_, payload):
    pad = (8 - len(payload) % 8) % 8
    return struct.pack("<II", type_, len(payload)) + payload + b"\0" * pad
def matrix(name, dim, values, logical=True):
    flags = struct.pack("<II", ((0x02 << 8) if logical else 0) | (9 if logical else 6), 0)  # mxUINT8 (9) logical, or mxDOUBLE (6)
    body = element(6, flags) + element(5, struct.pack("<3i", dim, dim, dim)) + element(1, name.encode())
    data = element(2, bytes(values)) if logical else element(9, struct.pack(f"<{len(values)}d", *values))
    return element(14, body + data)
def mat(*elements, compress=False):
    text = b"MATLAB 5.0 MAT-file, nvs fuzz seed".ljust(116, b" ")
    head = text + b"\0" * 8 + struct.pack("<H", 0x0100) + b"IM"
    if compress:
        elements = [element(15, zlib.compress(e)) for e in elements]
    return head + b"".join(elements)
cells = [1 if (i % 3 == 0) else 0 for i in range(27)]
put("mat", "uint8_3", mat(matrix("voxel", 3, cells)))
put("mat", "compressed_3", mat(matrix("voxel", 3, cells), compress=True))
put("mat", "double_2", mat(matrix("voxel", 2, [1.0, 0, 0, 1, 0, 1, 1, 0], logical=False)))
put("mat", "decoy_then_voxel", mat(matrix("s", 1, [1]), matrix("voxel", 2, [1] * 8), compress=True))

# Meshes: a tetrahedron in each format.
tet_v = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1)]
tet_f = [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)]
put("obj", "tet", "".join(f"v {x} {y} {z}\n" for x, y, z in tet_v) + "".join(f"f {a+1} {b+1} {c+1}\n" for a, b, c in tet_f))
put("obj", "tet_uv_normals", "mtllib model.mtl\nusemtl red\n" + "".join(f"v {x} {y} {z}\n" for x, y, z in tet_v) +
    "vt 0 0\nvt 1 0\nvt 0 1\nvn 0 0 1\n" + "".join(f"f {a+1}/1/1 {b+1}/2/1 {c+1}/3/1\n" for a, b, c in tet_f))
put("obj", "quad_negative_index", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf -4 -3 -2 -1\n")
put("off", "tet", "OFF\n4 4 6\n" + "".join(f"{x} {y} {z}\n" for x, y, z in tet_v) + "".join(f"3 {a} {b} {c}\n" for a, b, c in tet_f))
put("off", "quad_comments", "OFF # a quad\n4 1 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n")
def stl_ascii():
    out = "solid tet\n"
    for f in tet_f:
        out += " facet normal 0 0 0\n  outer loop\n" + "".join(f"   vertex {tet_v[i][0]} {tet_v[i][1]} {tet_v[i][2]}\n" for i in f) + "  endloop\n endfacet\n"
    return out + "endsolid tet\n"
def stl_binary():
    out = b"nvs fuzz seed".ljust(80, b" ") + struct.pack("<I", len(tet_f))
    for f in tet_f:
        out += struct.pack("<3f", 0, 0, 0) + b"".join(struct.pack("<3f", *tet_v[i]) for i in f) + b"\0\0"
    return out
put("stl", "tet_ascii", stl_ascii())
put("stl", "tet_binary", stl_binary())

# safetensors: u64 header length, JSON header, data.
def safetensors(tensors, metadata=None):
    header, data = {}, b""
    for name, (dtype, shape, raw) in tensors.items():
        header[name] = {"dtype": dtype, "shape": shape, "data_offsets": [len(data), len(data) + len(raw)]}
        data += raw
    if metadata:
        header["__metadata__"] = metadata
    h = json.dumps(header).encode()
    return struct.pack("<Q", len(h)) + h + data
put("safetensors", "f32_i64", safetensors({"conv.weight": ("F32", [2, 1, 1, 1], struct.pack("<2f", 0.5, -1)),
                                           "bn.num_batches_tracked": ("I64", [], struct.pack("<q", 7))}, {"step": "3"}))
put("safetensors", "f64_i32_scalar", safetensors({"a": ("F64", [2], struct.pack("<2d", 1, 2)), "b": ("I32", [1], struct.pack("<i", 5))}))
put("safetensors", "empty", safetensors({}))

# PNG: 2x2 RGBA and 3x1 grey, filter type 0.
def png(width, height, colour_type, channels, pixels):
    def chunk(kind, body):
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))
    rows = b"".join(b"\0" + bytes(pixels[y * width * channels:(y + 1) * width * channels]) for y in range(height))
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, colour_type, 0, 0, 0)) +
            chunk(b"IDAT", zlib.compress(rows)) + chunk(b"IEND", b""))
put("png", "rgba_2x2", png(2, 2, 6, 4, [255, 0, 0, 255, 0, 255, 0, 128, 0, 0, 255, 0, 9, 9, 9, 255]))
put("png", "grey_3x1", png(3, 1, 0, 1, [0, 128, 255]))

# Configurations: a file preset over small, one over pix2vox, one with every trunk field.
put("config", "base_small_override", json.dumps({"base": "small", "training": {"batch": 2}}))
put("config", "base_pix2vox", json.dumps({"base": "pix2vox", "comment": "seed"}))
put("config", "image_size_128", json.dumps({"base": "small", "image_size": 128}))  # refused: 16x16 maps

# Dataset index: the target's scratch store holds one complete object chair/a1 with 11 views;
# after a NUL byte, the rest of the input replaces chair/a1/views.json.
index = {"format": "nvs-dataset", "version": 1, "views": 11, "image_size": 8, "voxel_dim": 4, "seed": 1,
         "objects": [{"category": "chair", "id": "a1", "split": "train"}]}
put("index", "one_object", json.dumps(index))
put("index", "missing_object", json.dumps({**index, "objects": index["objects"] + [{"category": "sofa", "id": "b2", "split": "test"}]}))
views = {"views": [{"index": i, "azimuth": a, "elevation": e, "distance": 1.8, "fov": 60.0, "image": f"{i:02d}.png"}
                   for i, (a, e) in enumerate([(0, 0), (60, 0), (120, 0), (0, 30), (90, 30), (180, 30), (270, 30), (45, 60), (135, 60), (225, 60), (315, 60)])]}
put("index", "with_views", json.dumps(index) + "\0" + json.dumps(views))

# Pix3D: the target's scratch directory holds img/chair/0001.png, mask/chair/0001.png and
# model/chair/X/voxel.mat.
record = {"img": "img/chair/0001.png", "mask": "mask/chair/0001.png", "voxel": "model/chair/X/voxel.mat", "category": "chair",
          "cam_position": [0.5, 0.3, 1.2], "focal_length": 35.0, "img_size": [64, 48], "bbox": [1, 2, 60, 40],
          "truncated": False, "occluded": False}
put("pix3d", "one_record", json.dumps([record]))
put("pix3d", "two_records", json.dumps([record, {**record, "img": "img/chair/0002.png", "mask": "mask/chair/0002.png", "cam_position": [-1, 0, 0]}]))
put("pix3d", "same_image_twice", json.dumps([record, record]))  # refused

# R2N2: the target's scratch tree holds one airplane with 00.png and 01.png; the input is its
# rendering_metadata.txt, and after a NUL byte its renderings.txt.
metadata = "25.3 26.7 0 0.83 25\n312.1 28.4 0 0.71 25\n"
put("r2n2", "two_views", metadata)
put("r2n2", "two_views_listed", metadata + "\0" + "01.png\n00.png\n")
put("r2n2", "three_views", metadata + "90 30 0 0.8 25\n")  # refused: 3 views for 2 images
