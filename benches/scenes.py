"""Simulate every shipped scene's preview and write its cost into docs/performance.md.

usage: python3 benches/scenes.py [DOC] [--froth BIN] [--out DIR] [--variant NAME]

For each pipeline/<scene>/scene.toml, runs
`BIN simulate SCENE --variant NAME --out DIR/<scene> --force --threads 2`
(BIN default target/dist/froth, DIR default out/bench_scenes, NAME default
preview), and records its wall time, its peak resident memory (the child's
maximum resident set size), the particles and bubbles of its last frame and
the steps. The table replaces the lines between `<!-- bench:scenes:begin -->`
and `<!-- bench:scenes:end -->` in DOC (default docs/performance.md).
"""
import glob
import os
import re
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from ratios import replace_block, write_atomic  # noqa: E402


def vertex_count(path):
    """The `element vertex N` of a PLY header, and its `step` comment."""
    count, step = 0, 0
    with open(path, "rb") as f:
        for raw in f:
            line = raw.decode("ascii", "replace").strip()
            if line.startswith("element vertex "):
                count = int(line.split()[2])
            elif line.startswith("comment step "):
                step = int(line.split()[2])
            elif line == "end_header":
                break
    return count, step


def last(folder, pattern):
    files = sorted(glob.glob(os.path.join(folder, pattern)))
    return files[-1] if files else None


# Runs a command with its output discarded and prints its peak resident set
# size (KiB): a fresh process per scene, so each peak is that scene's own.
WRAPPER = (
    "import resource, subprocess, sys\n"
    "r = subprocess.run(sys.argv[1:], stdout=subprocess.DEVNULL)\n"
    "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)\n"
    "sys.exit(r.returncode)\n"
)


def run(froth, scene, variant, out):
    cmd = [froth, "simulate", scene, "--variant", variant, "--out", out, "--force", "--threads", "2"]
    start = time.monotonic()
    proc = subprocess.run([sys.executable, "-c", WRAPPER, *cmd], capture_output=True, text=True)
    wall = time.monotonic() - start
    if proc.returncode != 0:
        sys.exit(f"scenes.py: {' '.join(cmd)} failed:\n{proc.stderr}")
    timers = [line for line in proc.stderr.splitlines() if line.startswith("simulate: time in")]
    particles, steps = vertex_count(last(os.path.join(out, "particles"), "fluid.*.ply"))
    bubbles_file = last(os.path.join(out, "bubbles"), "bubbles.*.ply")
    bubbles = vertex_count(bubbles_file)[0] if bubbles_file else None
    frames = len(glob.glob(os.path.join(out, "particles", "fluid.*.ply")))
    return {
        "wall": wall,
        "peak": int(proc.stdout.split()[-1]) if proc.stdout.split() else None,
        "particles": particles,
        "bubbles": bubbles,
        "steps": steps,
        "frames": frames,
        "timers": timers[-1][len("simulate: time in ") :] if timers else "",
    }


def main(argv):
    args = list(argv)
    opts = {"--froth": "target/dist/froth", "--out": "out/bench_scenes", "--variant": "preview"}
    for key in list(opts):
        if key in args:
            i = args.index(key)
            opts[key] = args[i + 1]
            del args[i : i + 2]
    doc = args[0] if args else "docs/performance.md"
    rows = [
        "| scene | frames | particles at the end | bubbles at the end | steps | simulate (wall) | peak memory | where the time goes |",
        "|---|--:|--:|--:|--:|--:|--:|---|",
    ]
    for scene in sorted(glob.glob("pipeline/*/scene.toml")):
        name = os.path.basename(os.path.dirname(scene))
        with open(scene) as f:
            if not re.search(rf"^\[variant\.{re.escape(opts['--variant'])}\]", f.read(), re.M):
                continue
        r = run(opts["--froth"], scene, opts["--variant"], os.path.join(opts["--out"], name))
        peak = f"{r['peak'] / 1024:.0f} MiB" if r["peak"] else "-"
        bubbles = f"{r['bubbles']:,}" if r["bubbles"] is not None else "-"
        print(f"scenes.py: {name}: {r['wall']:.1f} s, {r['particles']} particles", file=sys.stderr)
        rows.append(
            f"| `{name}` | {r['frames']} | {r['particles']:,} | {bubbles} | {r['steps']:,} | "
            f"{r['wall']:.1f} s | {peak} | {r['timers']} |"
        )
    with open(doc) as f:
        text = f.read()
    text = replace_block(text, "scenes", "\n".join(rows))
    write_atomic(doc, text)


if __name__ == "__main__":
    main(sys.argv[1:])
