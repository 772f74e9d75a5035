"""Write the benchmarks' ratios into docs/performance.md.

usage: python3 benches/ratios.py [DOC] [--surface OUT]

Reads what the benchmarks left behind and replaces, in DOC (default
docs/performance.md), the lines between each block's markers
`<!-- bench:NAME:begin -->` and `<!-- bench:NAME:end -->`:

- step: criterion's medians of `cargo bench --bench step`
  (target/criterion/**/new/estimates.json, named by benchmark.json);
- vdb: target/bench/vdb.json, written by `cargo bench --bench vdb`;
- surface: OUT/hyperfine.json and OUT/errors.txt, written by
  `sh benches/surface/run.sh OUT` (default OUT: out/bench_sphere).

A block whose results are missing is left as it is, and said so. Every
ratio in a block comes from one run of its benchmark.
"""
import glob
import json
import os
import re
import sys

# (label, numerator, denominator): each a benchmark's full id or its prefix.
STEP_RATIOS = [
    ("mixing on / off (100k step)", "mixing/step_100k_on", "mixing/step_100k_off"),
    ("surface tension on / off (100k step)", "tension/step_100k_on", "tension/step_100k_off"),
    ("200k bubbles' step / the 100k liquid's step", "bubbles/bubble_step_200k", "bubbles/liquid_step_100k"),
    ("list build: rows hash / scattered hash", "lists/build_100k_rows", "lists/build_100k"),
    ("list build: fine hash / scattered hash", "lists/build_100k_fine", "lists/build_100k"),
    ("dam break 0.05 s: DFSPH / WCSPH", "pressure/dfsph_dambreak_50ms", "pressure/wcsph_dambreak_50ms"),
    ("column 0.1 s: warm start / cold", "pressure/dfsph_column_100ms_warm", "pressure/dfsph_column_100ms_cold"),
    ("column 0.1 s: Chebyshev / plain", "pressure/dfsph_column_100ms_chebyshev", "pressure/dfsph_column_100ms_cold"),
    (
        "column 0.1 s: warm Chebyshev / cold plain",
        "pressure/dfsph_column_100ms_warm_chebyshev",
        "pressure/dfsph_column_100ms_cold",
    ),
]


def replace_block(text, name, body):
    begin, end = f"<!-- bench:{name}:begin -->", f"<!-- bench:{name}:end -->"
    if text.count(begin) != 1 or text.count(end) != 1 or text.index(end) < text.index(begin):
        sys.exit(f"ratios.py: the document needs one `{begin}` before one `{end}`")
    head, rest = text.split(begin)
    _, tail = rest.split(end)
    return f"{head}{begin}\n{body.rstrip()}\n{end}{tail}"


def write_atomic(path, text):
    """Write `text` to `path` under a temporary name, then rename it."""
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        f.write(text)
    os.replace(tmp, path)


def criterion_medians(root="target/criterion"):
    """Median time (s) of every benchmark, by its full id."""
    out = {}
    for bench in glob.glob(os.path.join(root, "**", "new", "benchmark.json"), recursive=True):
        folder = os.path.dirname(bench)
        try:
            with open(bench) as f:
                full_id = json.load(f)["full_id"]
            with open(os.path.join(folder, "estimates.json")) as f:
                out[full_id] = json.load(f)["median"]["point_estimate"] * 1e-9
        except (OSError, KeyError, ValueError):
            continue
    return out


def lookup(medians, key):
    hits = [v for k, v in medians.items() if k == key or k.startswith(key + ":") or k.startswith(key + "/")]
    return hits[0] if len(hits) == 1 else None


def ms(seconds):
    return f"{seconds * 1e3:.1f} ms"


def step_block(medians):
    rows = ["| ratio | benchmarks (medians) | ratio |", "|---|---|--:|"]
    for label, num, den in STEP_RATIOS:
        a, b = lookup(medians, num), lookup(medians, den)
        if a is None or b is None:
            rows.append(f"| {label} | `{num}`, `{den}`: not run | - |")
        else:
            rows.append(f"| {label} | `{num}` {ms(a)} / `{den}` {ms(b)} | {a / b:.2f} |")
    rows += ["", "| step | particles | median | particle-steps per second |", "|---|--:|--:|--:|"]
    def particles(key):
        tail = key.rsplit(":", 1)[-1]
        return int(tail) if ":" in key and tail.isdigit() else 0

    for key in sorted((k for k in medians if k.startswith("step/full/")), key=particles):
        n = particles(key)
        rate = f"{n / medians[key] / 1e6:.2f} M" if n else "-"
        rows.append(f"| `{key}` | {n:,} | {ms(medians[key])} | {rate} |")
    for key in ("step/density_10k", "step/forces_10k"):
        if key in medians:
            rows.append(f"| `{key}` | 10,000 | {ms(medians[key])} | |")
    return "\n".join(rows)


def vdb_block(path="target/bench/vdb.json"):
    with open(path) as f:
        r = json.load(f)
    rows = ["| writer | time | file | ratio to OpenVDB's time |", "|---|--:|--:|--:|"]
    base = r.get("openvdb", {}).get("seconds")
    names = [("froth_zip", "froth, zip"), ("froth_raw", "froth, uncompressed"), ("openvdb", "OpenVDB 10, its default")]
    for key, label in names:
        if key in r:
            e = r[key]
            ratio = f"{e['seconds'] / base:.2f}" if base else "no baseline"
            rows.append(f"| {label} | {ms(e['seconds'])} | {e['bytes'] / 1e6:.2f} MB | {ratio} |")
    return "\n".join(rows)


def surface_block(out):
    with open(os.path.join(out, "hyperfine.json")) as f:
        runs = {r["command"]: r["mean"] for r in json.load(f)["results"]}
    errors = {}
    with open(os.path.join(out, "errors.txt")) as f:
        for line in f:
            m = re.match(r"(.*?): (\d+) triangles, volume ([-+.\d]+)%, area ([-+.\d]+)%", line.strip())
            if m:
                errors[os.path.basename(m.group(1))] = (int(m.group(2)), m.group(3), m.group(4))
    meshes = {
        "froth surface (defaults: cube dx, smoothing)": "froth.obj",
        "froth surface (no smoothing)": "froth_raw.obj",
        "splashsurf cube 1.0 dx": "ss_c2.0.obj",
        "splashsurf cube 0.5 dx": "ss_c1.0.obj",
        "splashsurf cube 1.0 dx, smoothing": "ss_c2.0_smooth.obj",
    }
    base = runs.get("splashsurf cube 1.0 dx")
    rows = [
        "| command | mean | ratio to splashsurf (cube 1 dx) | volume | area | triangles |",
        "|---|--:|--:|--:|--:|--:|",
    ]
    for name, mesh in meshes.items():
        if name in runs:
            tri, vol, area = errors.get(mesh, (0, "?", "?"))
            ratio = f"{runs[name] / base:.2f}" if base else "-"
            rows.append(f"| {name} | {ms(runs[name])} | {ratio} | {vol}% | {area}% | {tri:,} |")
    return "\n".join(rows)


def main(argv):
    args = list(argv)
    surface_out = "out/bench_sphere"
    if "--surface" in args:
        i = args.index("--surface")
        surface_out = args[i + 1]
        del args[i : i + 2]
    doc = args[0] if args else "docs/performance.md"
    with open(doc) as f:
        text = f.read()
    medians = criterion_medians()
    if medians:
        text = replace_block(text, "step", step_block(medians))
        print(f"ratios.py: step ratios from {len(medians)} criterion results")
    else:
        print("ratios.py: no criterion results (cargo bench --bench step); step block left as it is")
    for name, make in [("vdb", vdb_block), ("surface", lambda: surface_block(surface_out))]:
        try:
            text = replace_block(text, name, make())
            print(f"ratios.py: {name} ratios written")
        except OSError as e:
            print(f"ratios.py: {name} block left as it is ({e.filename} missing)")
    write_atomic(doc, text)


if __name__ == "__main__":
    main(sys.argv[1:])
