#!/usr/bin/env python3
"""A Pix3D-layout fixture made from a store of `nvs data make`, for tests/cli_eval.sh:
    make_pix3d_fixture.py STORE OUT VIEWS
For every test object of STORE, one "photograph" per view in VIEWS (comma-separated indices of
the store's views): the render composited onto grey as an RGB PNG (img/), its alpha as a grey
mask (mask/), the camera position of that view (cam_position, as Pix3D gives it), and the
object's voxels at twice the store's resolution as a MATLAB Level 5 voxel.mat (model/), so the
evaluation's resampling is exercised. The first object also gets a second photograph at its
first view (which the evaluation leaves out), and one extra model has a photograph at one view
only (left out too). Writes OUT/pix3d.json. Standard library only (zlib, struct, json)."""
import json, math, os, struct, sys, zlib

def read_png_rgba(path):
    data = open(path, "rb").read()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", path
    pos, idat, w = 8, b"", 0
    while pos < len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        if kind == b"IHDR":
            w, h, depth, colour = struct.unpack(">IIBB", body[:10])
            assert depth == 8 and colour == 6, f"{path}: 8-bit RGBA expected"
        elif kind == b"IDAT":
            idat += body
        pos += 12 + n
    raw, stride, rows, prev = zlib.decompress(idat), w * 4, [], bytearray(w * 4)
    for y in range(h):
        f, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - 4] if i >= 4 else 0
            b, c = prev[i], prev[i - 4] if i >= 4 else 0
            if f == 1: line[i] = (line[i] + a) & 255
            elif f == 2: line[i] = (line[i] + b) & 255
            elif f == 3: line[i] = (line[i] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append(line)
        prev = line
    return w, h, rows

def write_png(path, w, h, colour, channels, rows):
    def chunk(kind, body):
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))
    raw = b"".join(b"\0" + bytes(r) for r in rows)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, colour, 0, 0, 0)) +
                chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))

def read_binvox(path):  # -> dim, cells in x y z order (z fastest)
    data = open(path, "rb").read()
    head, body = data.split(b"data\n", 1)
    dim = int(head.split(b"dim ")[1].split()[0])
    flat = bytearray()
    for i in range(0, len(body), 2):
        flat += bytes([body[i]]) * body[i + 1]
    cells = bytearray(dim ** 3)  # binvox: x, z, y with y fastest
    for x in range(dim):
        for z in range(dim):
            for y in range(dim):
                cells[(x * dim + y) * dim + z] = flat[(x * dim + z) * dim + y]
    return dim, cells

def write_mat(path, dim, cells):  # uint8 logical 'voxel'; voxel(i, j, k) = cell (i, k, D - 1 - j) (mat_file.hpp)
    def element(kind, payload):
        return struct.pack("<II", kind, len(payload)) + payload + b"\0" * ((8 - len(payload) % 8) % 8)
    values = bytearray(dim ** 3)
    for k in range(dim):
        for j in range(dim):
            for i in range(dim):
                values[i + dim * (j + dim * k)] = cells[(i * dim + k) * dim + (dim - 1 - j)]
    body = (element(6, struct.pack("<II", (0x02 << 8) | 9, 0)) + element(5, struct.pack("<3i", dim, dim, dim)) +
            element(1, b"voxel") + element(2, bytes(values)))
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "wb") as f:
        f.write(b"MATLAB 5.0 MAT-file, nvs test fixture".ljust(116, b" ") + b"\0" * 8 + struct.pack("<H", 0x0100) + b"IM")
        f.write(element(15, zlib.compress(element(14, body))))

def photograph(store_obj, out, name, view):
    w, h, rows = read_png_rgba(os.path.join(store_obj, view["image"]))
    rgb = [bytearray(b for x in range(w) for b in [(r[4 * x + c] * r[4 * x + 3] + 128 * (255 - r[4 * x + 3])) // 255 for c in range(3)]) for r in rows]
    write_png(os.path.join(out, "img", name + ".png"), w, h, 2, 3, rgb)
    write_png(os.path.join(out, "mask", name + ".png"), w, h, 0, 1, [bytearray(r[4 * x + 3] for x in range(w)) for r in rows])
    a, e, d = math.radians(view["azimuth"]), math.radians(view["elevation"]), view["distance"]
    return {"img": f"img/{name}.png", "mask": f"mask/{name}.png", "cam_position": [d * math.cos(e) * math.sin(a), d * math.sin(e), d * math.cos(e) * math.cos(a)],
            "focal_length": 16.0 / math.tan(math.radians(view["fov"]) / 2), "img_size": [w, h], "truncated": False, "occluded": False}

def main():
    store, out, picks = sys.argv[1], sys.argv[2], [int(v) for v in sys.argv[3].split(",")]
    index = json.load(open(os.path.join(store, "index.json")))
    records = []
    tests = [o for o in index["objects"] if o["split"] == "test"]
    for n, o in enumerate(tests):
        obj = os.path.join(store, o["category"], o["id"])
        views = json.load(open(os.path.join(obj, "views.json")))["views"]
        dim, cells = read_binvox(os.path.join(obj, "model.binvox"))
        fine = bytearray((2 * dim) ** 3)
        for x in range(2 * dim):
            for y in range(2 * dim):
                for z in range(2 * dim):
                    fine[(x * 2 * dim + y) * 2 * dim + z] = cells[((x // 2) * dim + y // 2) * dim + z // 2]
        voxel = f"model/{o['category']}/{o['id']}/voxel.mat"
        write_mat(os.path.join(out, voxel), 2 * dim, fine)
        fine_first = fine if n == 0 else fine_first
        shots = picks + ([picks[0]] if n == 0 else [])
        for k, v in enumerate(shots):
            records.append({**photograph(obj, out, f"{o['category']}/{o['id']}_{k}", views[v]), "category": o["category"], "voxel": voxel})
    o = tests[0]  # a model seen from one view only
    obj = os.path.join(store, o["category"], o["id"])
    views = json.load(open(os.path.join(obj, "views.json")))["views"]
    records.append({**photograph(obj, out, f"{o['category']}/single", views[picks[0]]), "category": o["category"],
                    "voxel": f"model/{o['category']}/single/voxel.mat"})
    write_mat(os.path.join(out, "model", o["category"], "single", "voxel.mat"), 2 * dim, fine_first)
    with open(os.path.join(out, "pix3d.json"), "w") as f:
        json.dump(records, f, indent=1)
    print(f"{len(records)} photographs of {len(tests) + 1} models -> {out}/pix3d.json")

main()
