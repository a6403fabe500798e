#!/usr/bin/env bash
# nvs-bench writes the documented JSON (a quick subset: the smallest GEMM and the latencies).
set -u
bench=$1
out=$(mktemp)
trap 'rm -f "$out"' EXIT
"$bench" --runs 3 --filter 'empty_dispatch|fma_peak' --json "$out" || exit 1
python3 - "$out" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
assert d["device"] and d["device_type"] in ("cpu", "discrete", "integrated", "virtual", "other"), d
names = {(r["name"], r["pass"]) for r in d["results"]}
assert ("empty_dispatch", "submit") in names and ("fma_peak", "forward") in names, names
for r in d["results"]:
    for k in ("name", "pass", "shape", "median_ms", "runs"):
        assert k in r, (k, r)
    assert r["median_ms"] > 0
print("bench JSON ok:", len(d["results"]), "results")
PY
