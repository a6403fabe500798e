#!/usr/bin/env bash
# nvs-bench writes the documented JSON (a quick subset: the smallest GEMM and the latencies),
# --shape selects kernel benchmarks by their shape text, and on lavapipe a targeted result
# (relu's 3 GB/s) says whether its figure met the target.
set -u
bench=$1
out=$(mktemp) one=$(mktemp) none=$(mktemp)
trap 'rm -f "$out" "$one" "$none"' EXIT
"$bench" --runs 3 --filter 'empty_dispatch|fma_peak' --json "$out" || exit 1
"$bench" --runs 1 --filter '^relu:forward$' --shape '^small 22x32x32x32$' --json "$one" || exit 1
"$bench" --runs 1 --filter '^relu:' --shape 'no such shape' --json "$none" || exit 1
python3 - "$out" "$one" "$none" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
assert d["device"] and d["device_type"] in ("cpu", "discrete", "integrated", "virtual", "other"), d
names = {(r["name"], r["pass"]) for r in d["results"]}
assert ("empty_dispatch", "submit") in names and ("fma_peak", "forward") in names, names
for r in d["results"]:
    for k in ("name", "pass", "shape", "median_ms", "runs"):
        assert k in r, (k, r)
    assert r["median_ms"] > 0
d_one = json.load(open(sys.argv[2]))
one, none = d_one["results"], json.load(open(sys.argv[3]))["results"]
assert [(r["name"], r["pass"], r["shape"]) for r in one] == [("relu", "forward", "small 22x32x32x32")], one
assert none == [], none
if "llvmpipe" in d["device"]:
    assert all("target" not in r for r in d["results"]) and d["targets"] == {"rows": 0, "met": 0}, d
    t = one[0]["target"]
    assert t["unit"] == "gbps" and t["min"] == 3 and t["met"] == (one[0]["gbps"] >= 3), one
    assert d_one["targets"] == {"rows": 1, "met": int(t["met"])}, d_one
else:
    assert "targets" not in d and all("target" not in r for r in one), one
print("bench JSON ok:", len(d["results"]), "results")
PY
