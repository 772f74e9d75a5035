"""Time `froth preview` against a POV-Ray render of the same frame at the same size.

usage: python3 benches/preview.py [DOC] [--froth BIN] [--out DIR] [--frame F] [--povray BIN]

For each pipeline/<scene>/scene.toml with a `preview` variant, simulates
frames 1 to F (default 3) into DIR/<scene> (default out/bench_preview) with
BIN (default target/dist/froth) on 2 threads, surfaces frame F (and writes
its bubble includes), writes its POV-Ray scene, then times

- `BIN --threads 2 preview SCENE --variant preview --frames F --force` with
  the GIF and MP4 off, the fastest of 3 runs (a whole process: loading the
  scene, reading the cache, drawing and writing the PNG), and
- the make rule of frame F's beauty pass, `make -C DIR/<scene> -f
  povray/<scene>.mk render/beauty/<scene>.<F>.png`, once (POV-Ray on every
  core it finds),

both at 640x360 (`--set` on [render] and [preview] for `froth scene` and
`froth preview`, so both also frame the same camera). The table replaces the lines between
`<!-- bench:preview:begin -->` and `<!-- bench:preview:end -->` in DOC
(default docs/performance.md).
"""
import glob
import os
import re
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from ratios import replace_block, write_atomic  # noqa: E402
from scenes import vertex_count  # noqa: E402


def froth(binary, *args):
    proc = subprocess.run([binary, "--threads", "2", *args], capture_output=True, text=True)
    if proc.returncode != 0:
        sys.exit(f"preview.py: froth {' '.join(args)} failed:\n{proc.stderr}")
    return proc.stderr


def timed(cmd, **kw):
    start = time.monotonic()
    proc = subprocess.run(cmd, capture_output=True, text=True, **kw)
    wall = time.monotonic() - start
    if proc.returncode != 0:
        sys.exit(f"preview.py: {' '.join(cmd)} failed:\n{proc.stderr}")
    return wall


def bench(opts, scene, name):
    out = os.path.join(opts["--out"], name)
    f = int(opts["--frame"])
    common = [scene, "--variant", "preview", "--out", out]
    size = [f"{t}.{k}={v}" for t in ["render", "preview"] for k, v in [("width", 640), ("height", 360)]]
    size = [a for s in size for a in ["--set", s]]
    froth(opts["--froth"], "simulate", *common, "--frames", f"1-{f}")
    for stage in ["surface", "instance", "scene"]:
        if stage == "instance" and not glob.glob(os.path.join(out, "bubbles", "*.ply")):
            continue
        froth(opts["--froth"], stage, *common, "--frames", str(f), *size)
    off = ["--set", "preview.gif=false", "--set", "preview.mp4=false"]
    cmd = [opts["--froth"], "--threads", "2", "preview", *common, "--frames", str(f), "--force", "--quiet", *off, *size]
    preview = min(timed(cmd) for _ in range(3))
    png = f"render/beauty/{name}.{f:04d}.png"
    if os.path.exists(os.path.join(out, png)):
        os.remove(os.path.join(out, png))
    povray = timed(["make", "-C", out, "-f", f"povray/{name}.mk", png, f"POVRAY={opts['--povray']}"])
    particles = vertex_count(os.path.join(out, "particles", f"fluid.{f:04d}.ply"))[0]
    bubbles_file = os.path.join(out, "bubbles", f"bubbles.{f:04d}.ply")
    bubbles = vertex_count(bubbles_file)[0] if os.path.exists(bubbles_file) else None
    return preview, povray, particles, bubbles


def main(argv):
    args = list(argv)
    opts = {"--froth": "target/dist/froth", "--out": "out/bench_preview", "--frame": "3", "--povray": "povray"}
    for key in list(opts):
        if key in args:
            i = args.index(key)
            opts[key] = args[i + 1]
            del args[i : i + 2]
    doc = args[0] if args else "docs/performance.md"
    rows = [
        f"| scene (frame {opts['--frame']}, 640x360) | particles | bubbles | `froth preview` | POV-Ray beauty pass | ratio |",
        "|---|--:|--:|--:|--:|--:|",
    ]
    for scene in sorted(glob.glob("pipeline/*/scene.toml")):
        name = os.path.basename(os.path.dirname(scene))
        with open(scene) as f:
            if not re.search(r"^\[variant\.preview\]", f.read(), re.M):
                continue
        preview, povray, particles, bubbles = bench(opts, scene, name)
        print(f"preview.py: {name}: preview {preview * 1e3:.0f} ms, POV-Ray {povray:.1f} s", file=sys.stderr)
        b = f"{bubbles:,}" if bubbles is not None else "-"
        rows.append(
            f"| `{name}` | {particles:,} | {b} | {preview * 1e3:.0f} ms | {povray:.2f} s | {povray / preview:.0f} |"
        )
    with open(doc) as f:
        text = f.read()
    text = replace_block(text, "preview", "\n".join(rows))
    write_atomic(doc, text)


if __name__ == "__main__":
    main(sys.argv[1:])
