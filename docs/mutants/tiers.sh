#!/usr/bin/env bash
# Tier power: `none` (the unmutated tree) and each code mutant of docs/mutants/*.patch, built as
# docs/mutants/common.sh builds it, then `granshear validate --no-peers` of each tier in TIERS
# (default "quick ci") against the stored references (for the control also without the
# contact-law quantities: common.sh's tier_lines). Prints per mutant and tier the summary line
# and every check that did not pass; OUT = TIERS_OUT or a new temporary directory, then
# `docs/mutants/tiers_table.py OUT` prints the table. Usage, from the repository root:
# docs/mutants/tiers.sh [NAME...] (default: none and every patch). Per mutant: the rebuild
# (about 1 min), 0.5 CPU-minute for quick and 1-1.5 for ci.
set -euo pipefail
. docs/mutants/common.sh
out=${TIERS_OUT:-$(mktemp -d)}
tiers=${TIERS:-quick ci}
names=("$@")
[ ${#names[@]} -gt 0 ] || names=($(mutant_names with-none))
tiers_prepare "$tiers"
for m in "${names[@]}"; do
  if ! build_mutant "$m" "$out"; then
    echo "$m: build failed ($out/$m.build)"
    continue
  fi
  tier_lines "$m" "$out" "$tiers"
done
echo "outputs in $out"
