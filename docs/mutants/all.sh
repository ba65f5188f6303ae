#!/usr/bin/env bash
# run.sh and tiers.sh in one pass, each mutant built once: per mutant (default none and every
# patch), the gate row (appended to OUT/gate.md) and the tiers' lines (appended to
# OUT/tiers.txt), OUT = MUTANTS_OUT or a new temporary directory; OUT/progress has the times.
# The builds run one after another in the background while the runs of the mutants already
# built go on (the patches touch crates/ only, the runs read decks/ and reference/ of the
# scratch tree). Usage, from the repository root: docs/mutants/all.sh [NAME...]; TIERS as in
# tiers.sh.
set -euo pipefail
. docs/mutants/common.sh
out=${MUTANTS_OUT:-$(mktemp -d)}
mkdir -p "$out"
tiers=${TIERS:-quick ci}
names=("$@")
[ ${#names[@]} -gt 0 ] || names=($(mutant_names with-none))
tiers_prepare "$tiers"
[ -s "$out/gate.md" ] || gate_header >"$out/gate.md"
(
  for m in "${names[@]}"; do
    echo "$m: build start $(date -u +%H:%M:%S)" >>"$out/progress"
    if build_mutant "$m" "$out"; then
      echo "$m: built $(date -u +%H:%M:%S) ($(cat "$out/$m.build-time"))" >>"$out/progress"
      touch "$out/$m.built"
    else
      touch "$out/$m.build-failed"
    fi
  done
) &
builder=$!
for m in "${names[@]}"; do
  while [ ! -e "$out/$m.built" ] && [ ! -e "$out/$m.build-failed" ]; do sleep 10; done
  if [ -e "$out/$m.build-failed" ]; then
    printf '| %s | build failed (%s) | | | | | |\n' "$m" "$out/$m.build" >>"$out/gate.md"
    echo "$m: build failed ($out/$m.build)" >>"$out/tiers.txt"
    continue
  fi
  gate_row "$m" "$out" >>"$out/gate.md"
  echo "$m: gate done $(date -u +%H:%M:%S) ($(cat "$out/$m.gate-time"))" >>"$out/progress"
  tier_lines "$m" "$out" "$tiers" >>"$out/tiers.txt"
  echo "$m: tiers done $(date -u +%H:%M:%S)" >>"$out/progress"
done
wait "$builder"
cat "$out/gate.md" "$out/tiers.txt"
echo "outputs in $out"
