#!/bin/sh
# froth surface against splashsurf 0.14.1 on the same 100k-particle cache
# (a jittered lattice sphere of known volume N dx^3), timed by hyperfine in
# one run. Needs: cargo install splashsurf --version 0.14.1 (on PATH or in
# SPLASHSURF), hyperfine and python3-meshio (Debian; the Python is
# FROTH_PYTHON, default /usr/bin/python3, as in the tests). Writes
# OUT/hyperfine.json and OUT/errors.txt, which benches/ratios.py turns into
# the table in docs/performance.md.
#
#   sh benches/surface/run.sh [OUT]          # default OUT: out/bench_sphere
set -eu
OUT=${1:-out/bench_sphere}
FROTH=target/release/froth
SS=${SPLASHSURF:-splashsurf}
PY=${FROTH_PYTHON:-/usr/bin/python3}
SCENE=benches/surface/sphere.toml
for tool in "$SS" hyperfine; do
  command -v "$tool" > /dev/null || { echo "run.sh: $tool not found" >&2; exit 1; }
done
cargo build --release --bin froth --example bench_sphere
target/release/examples/bench_sphere "$OUT"
P="$OUT/particles/fluid.0001.ply"
N=$(sed -n 's/^element vertex \([0-9]*\)$/\1/p' "$P" | head -n 1)
# splashsurf: particle radius dx/2, smoothing length 2 radii (support 2 dx,
# as froth's), cube in radii; threshold 0.6 is its default.
SS_ARGS="-r 0.005 -l 2 --mt-particles=on -q"
"$SS" reconstruct "$P" $SS_ARGS -c 2.0 -t 0.6 -o "$OUT/ss_c2.0.obj"
"$SS" reconstruct "$P" $SS_ARGS -c 1.0 -t 0.6 -o "$OUT/ss_c1.0.obj"
"$SS" reconstruct "$P" $SS_ARGS -c 2.0 -t 0.6 --mesh-smoothing-iters 25 --mesh-cleanup=on -o "$OUT/ss_c2.0_smooth.obj"
$FROTH surface "$SCENE" --out "$OUT" --force 2> /dev/null
cp "$OUT/surface/polar.0001.obj" "$OUT/froth.obj"
$FROTH surface "$SCENE" --out "$OUT" --force --set surface.smoothing=0 2> /dev/null
cp "$OUT/surface/polar.0001.obj" "$OUT/froth_raw.obj"
"$PY" benches/surface/errors.py "$N" 0.01 "$OUT"/froth.obj "$OUT"/froth_raw.obj "$OUT"/ss_*.obj | tee "$OUT/errors.txt"
hyperfine --warmup 1 --runs 5 --export-markdown "$OUT/hyperfine.md" --export-json "$OUT/hyperfine.json" \
  -n "froth surface (defaults: cube dx, smoothing)" "$FROTH surface $SCENE --out $OUT --force" \
  -n "froth surface (no smoothing)" "$FROTH surface $SCENE --out $OUT --force --set surface.smoothing=0" \
  -n "splashsurf cube 1.0 dx" "$SS reconstruct $P $SS_ARGS -c 2.0 -t 0.6 -o $OUT/ss.obj" \
  -n "splashsurf cube 0.5 dx" "$SS reconstruct $P $SS_ARGS -c 1.0 -t 0.6 -o $OUT/ss.obj" \
  -n "splashsurf cube 1.0 dx, smoothing" "$SS reconstruct $P $SS_ARGS -c 2.0 -t 0.6 --mesh-smoothing-iters 25 --mesh-cleanup=on -o $OUT/ss.obj"
cat "$OUT/hyperfine.md"
