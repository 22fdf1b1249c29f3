#!/usr/bin/env bash
# Runs every named benchmark suite on a --release build and writes the tables to
# docs/suites/<name>.md (plus <name>_chunks.csv, one row per chunk, and <name>_scenes.csv, one row
# per scene with the online numbers and one aggregate row per side of the train / held-out split),
# each page stamped with date, commit and machine, and the README's tables rewritten from them.
# Usage: scripts/suites.sh [SUITE...] [-- -p name:=value ...]
# Environment: SUITES_OUT (scratch folder, default target/suites), SUITES_LIMIT (first N scenes).
set -euo pipefail
cd "$(dirname "$0")/.."
suites=()
while [[ $# -gt 0 && "$1" != "--" ]]; do suites+=("$1"); shift; done
[[ "${1:-}" == "--" ]] && shift
[[ ${#suites[@]} -eq 0 ]] && suites=(indoor unknown-scale single-view exterior real-drawings ambiguous tracking kidnap wrong-floorplan tours-ci walls)
out="${SUITES_OUT:-target/suites}"
limit=()
[[ -n "${SUITES_LIMIT:-}" ]] && limit=(--limit "$SUITES_LIMIT")
cargo build --release --bin floorplan_localizer
mkdir -p docs/suites "$out"
commit=$(git rev-parse --short HEAD 2>/dev/null || echo unknown)
git diff --quiet HEAD 2>/dev/null || commit="$commit + uncommitted changes"
stamp="$(date -u +%Y-%m-%d), commit $commit, $(nproc) cores"
for s in "${suites[@]}"; do
  start=$(date +%s)
  ./target/release/floorplan_localizer suite --name "$s" --out "$out" "${limit[@]}" "$@"
  # The page's second line says where its numbers came from (scripts/suite_tables.py reads it).
  { head -n 1 "$out/$s.md"; echo; echo "- generated: $stamp"; tail -n +2 "$out/$s.md"; } > "docs/suites/$s.md"
  # walls scores drawings, not chunks: it has no _chunks.csv.
  for csv in chunks scenes; do
    [[ -f "$out/${s}_${csv}.csv" ]] && cp "$out/${s}_${csv}.csv" "docs/suites/${s}_${csv}.csv"
  done
  echo "suite $s: $(( $(date +%s) - start )) s -> docs/suites/$s.md"
done
python3 scripts/suite_tables.py   # the README's tables from the pages
