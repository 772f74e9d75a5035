#!/usr/bin/env bash
# Holds a refactor to "same bytes": every shipped scene's `preview` variant,
# frames 1-3 of simulate, surface, volume, instance (scenes with bubbles)
# and scene, hashed file by file.
#
#   tests/bytes/same-bytes.sh record   # write tests/bytes/preview.sha256
#   tests/bytes/same-bytes.sh check    # the same files, the same hashes
#
# FROTH picks the binary (default target/release/froth, built first);
# OUT the scratch folder (default out/same-bytes, emptied first). Runs on
# 2 threads; the bytes do not depend on the thread count.
set -euo pipefail
cd "$(dirname "$0")/../.."
mode=${1:-check}
case "$mode" in record | check) ;; *) echo "usage: $0 record|check" >&2; exit 2 ;; esac
froth=${FROTH:-target/release/froth}
[ -n "${FROTH:-}" ] || cargo build --release --quiet
out=${OUT:-out/same-bytes}
rm -rf "$out"
mkdir -p "$out"
for scene in pipeline/*/scene.toml; do
  name=$(basename "$(dirname "$scene")")
  dir=$out/$name
  run() { "$froth" --threads 2 "$1" "$scene" --variant preview --frames 1-3 --out "$dir" >>"$out/$name.log" 2>&1; }
  run simulate
  run surface
  run volume
  # froth instance needs a bubble cache, which only scenes with [bubbles] write.
  if [ -n "$(ls -A "$dir/bubbles" 2>/dev/null)" ]; then run instance; fi
  run scene
  echo "$name: $(find "$dir" -type f | wc -l) files"
done
# Hash every file of every scene, named relative to the scratch folder.
hashes=$(cd "$out" && find . -mindepth 2 -type f | LC_ALL=C sort | xargs sha256sum)
if [ "$mode" = record ]; then
  printf '%s\n' "$hashes" > tests/bytes/preview.sha256
  echo "recorded $(wc -l < tests/bytes/preview.sha256) hashes in tests/bytes/preview.sha256"
else
  if diff <(printf '%s\n' "$hashes") tests/bytes/preview.sha256 > "$out/diff.txt"; then
    echo "same bytes: $(wc -l < tests/bytes/preview.sha256) files"
  else
    echo "bytes differ (< now, > recorded):" >&2
    cat "$out/diff.txt" >&2
    exit 1
  fi
fi
