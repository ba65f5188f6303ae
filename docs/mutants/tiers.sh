#!/usr/bin/env bash
# Tier power: each code mutant of docs/mutants/*.patch (and `none`, the unmutated tree) built as
# run.sh builds it (a scratch worktree of HEAD, its own target directory: reuse one across
# mutants so that each rebuild is incremental), then `granshear validate --no-peers` of each tier
# in TIERS (default "quick ci") against the stored references, twice on one cache: with the
# tier's quantities, and with the contact-law quantities (erot_frac, ft_fn, sliding) removed,
# the verdict the tier gave before they were added (the second run only compares). Prints per
# mutant and tier the summary line and every check that did not pass. Usage, from the
# repository root: docs/mutants/tiers.sh [NAME...] (default: none and every patch). About 8-13
# minutes of rebuild per mutant on this loaded 2-core VM, 0.5 CPU-minute for quick and 1 for ci.
set -euo pipefail
root=$(pwd)
scratch=${SCRATCH:-$root/../$(basename "$root")-scratch}
export CARGO_TARGET_DIR=${MUTANTS_TARGET_DIR:-$root/target/mutants}
out=${TIERS_OUT:-$(mktemp -d)}
tiers=${TIERS:-quick ci}
[ -d "$scratch" ] || git worktree add --detach "$scratch" HEAD >/dev/null
names=("$@")
[ ${#names[@]} -gt 0 ] || names=(none $(cd docs/mutants && ls *.patch | sed 's/\.patch$//'))
for t in $tiers; do
  sed -E 's/, "(erot_frac|ft_fn|sliding)"//g' "$scratch/decks/suites/$t.toml" \
    >"$scratch/decks/suites/$t-without-contact.toml"
done
for m in "${names[@]}"; do
  (cd "$scratch" && git checkout -q -- . && { [ "$m" = none ] || git apply "$root/docs/mutants/$m.patch"; })
  if ! (cd "$scratch" && cargo build --release --bin granshear >"$out/$m.build" 2>&1); then
    echo "$m: build failed ($out/$m.build)"
    (cd "$scratch" && git checkout -q -- .)
    continue
  fi
  cp "$CARGO_TARGET_DIR/release/granshear" "$out/bin-$m"
  (cd "$scratch" && git checkout -q -- .)
  for t in $tiers; do
    for s in "$t" "$t-without-contact"; do
      set +e
      (cd "$scratch" && "$out/bin-$m" validate --suite "decks/suites/$s.toml" --no-peers \
        --cache "$out/$m-cache" --out "$out/$m-reports" --jobs 2 --quiet >"$out/$m.$s.txt" 2>&1)
      code=$?
      set -e
      echo "$m $s (exit $code): $(head -1 "$out/$m.$s.txt")"
      grep -E '^  (FAIL|INCONCLUSIVE|ERROR|SKIPPED) ' "$out/$m.$s.txt" | sed -E 's/^  ([A-Z]+) [^[]*\[([^]]*)\] ([^:]*):.*/    \2 \3 \1/' || true
    done
  done
done
echo "outputs in $out"
