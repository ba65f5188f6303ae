# Shared by run.sh, tiers.sh and all.sh (sourced, from the repository root): the scratch worktree,
# the mutant builds and the two kinds of runs on a built mutant.
#
# Each mutant is built in a scratch worktree of HEAD (SCRATCH, default ../<this tree>-scratch;
# never this tree) into its own target directory (MUTANTS_TARGET_DIR, default target/mutants):
# cargo names a workspace crate's build by its path relative to the workspace root, so with this
# tree's target/release a later build here would reuse the last mutant's crates. One target
# directory serves every mutant, so each rebuild recompiles only the crates the patch reaches.
# `none` is the unmutated tree, the control. The builds are incremental (CARGO_INCREMENTAL=1
# unless set): a rebuild takes about a minute instead of ten here, and the unmutated binary
# built so gives the gate baselines' series byte for byte (the gate's `identical` counts).
root=$(pwd)
scratch=${SCRATCH:-$root/../$(basename "$root")-scratch}
export CARGO_TARGET_DIR=${MUTANTS_TARGET_DIR:-$root/target/mutants}
export CARGO_INCREMENTAL=${CARGO_INCREMENTAL:-1}
[ -d "$scratch" ] || git worktree add --detach "$scratch" HEAD >/dev/null

# Every mutant name: none (if $1 = with-none) and each docs/mutants/*.patch.
mutant_names() {
  [ "${1:-}" = with-none ] && echo none
  (cd "$root/docs/mutants" && ls *.patch | sed 's/\.patch$//')
}

# build_mutant NAME OUT: the binary of HEAD + NAME's patch as OUT/bin-NAME (the build log in
# OUT/NAME.build, its wall and CPU seconds in OUT/NAME.build-time); the scratch tree is reverted
# afterwards. Fails if the patch does not apply or the build fails.
build_mutant() {
  local m=$1 out=$2 ok=0
  (cd "$scratch" && git checkout -q -- .) || return 1
  if [ "$m" = none ] || (cd "$scratch" && git apply "$root/docs/mutants/$m.patch" 2>"$out/$m.build"); then
    if (cd "$scratch" && /usr/bin/time -f '%e s wall, %U+%S s CPU' -o "$out/$m.build-time" \
        cargo build --release --bin granshear >>"$out/$m.build" 2>&1); then
      cp "$CARGO_TARGET_DIR/release/granshear" "$out/bin-$m" && ok=1
    fi
  fi
  (cd "$scratch" && git checkout -q -- .)
  [ "$ok" = 1 ]
}

# gate_header / gate_row NAME OUT: `granshear gate` with OUT/bin-NAME on every code path (each
# SIMD level of this CPU, 1 and 2 threads) against the committed baselines, as one table row
# (gate_format): which layers failed and the gate's exit status. The gate's JSON is kept as
# OUT/NAME.gate.json, its exit status as OUT/NAME.gate-exit.
gate_header() {
  printf '| mutant | statistical: steady means, onset | statistical: paired transient | trajectory | SIMD bits | runs failed | whole gate (exit) |\n|---|---|---|---|---|---|---|\n'
}
gate_row() {
  local m=$1 out=$2 code
  set +e
  (cd "$scratch" && /usr/bin/time -f '%e s wall, %U+%S s CPU' -o "$out/$m.gate-time" \
    "$out/bin-$m" gate --json --quiet --work "$out/w-$m" >"$out/$m.gate.json" 2>"$out/$m.gate.err")
  code=$?
  set -e
  echo "$code" >"$out/$m.gate-exit"
  rm -rf "$out/w-$m"
  gate_format "$m" "$out" "$code"
}
# gate_format NAME OUT CODE: the row from OUT/NAME.gate.json. Columns: the "vs baseline: ..."
# checks that failed (steady means by TOST, the solidification onset) and the "paired
# transient: ..." ones, each with the number of code paths it failed on; the scenes whose
# golden trajectory deviates; SIMD bits = paths whose series differ from the widest SIMD level's;
# runs = paths where a run failed; the exit status (1 = caught).
gate_format() {
  local m=$1 out=$2 code=$3 paths stat paired traj simd runs whole
  if [ ! -s "$out/$m.gate.json" ]; then
    printf '| %s | gate error (exit %s): %s | | | | | |\n' "$m" "$code" "$(tail -1 "$out/$m.gate.err")"
    return
  fi
  paths=$(jq '[.scenes[] | .path] | unique | length' "$out/$m.gate.json")
  layer() {
    jq -r --arg p "$1: " '[.scenes[] | .scene as $s | .failures[] | select(startswith($p)) | "\($s) \(.[($p | length):] | split(" (")[0])"] | group_by(.) | map("\(.[0]) (\(length) of '"$paths"' paths)") | if length == 0 then "not caught" else join("; ") end' "$out/$m.gate.json"
  }
  stat=$(layer "vs baseline")
  paired=$(layer "paired transient")
  traj=$(jq -r '[.scenes[] | select(any(.failures[]; startswith("trajectory:"))) | .scene] | unique | if length == 0 then "not caught" else "caught (" + join(", ") + ")" end' "$out/$m.gate.json")
  simd=$(jq -r '[.scenes[] | select(any(.failures[]; test("differ from the widest SIMD"))) | "\(.scene) \(["scalar", "avx2", "avx512"][.path.simd])/\(.path.threads)t"] | if length == 0 then "-" else join(", ") end' "$out/$m.gate.json")
  runs=$(jq -r '[.scenes[] | select((.run_failures | length) > 0) | "\(.scene) \(["scalar", "avx2", "avx512"][.path.simd])/\(.path.threads)t"] | if length == 0 then "-" else join(", ") end' "$out/$m.gate.json")
  whole=$([ "$code" = 1 ] && echo "caught ($code)" || echo "NOT caught ($code)")
  printf '| %s | %s | %s | %s | %s | %s | %s |\n' "$m" "$stat" "$paired" "$traj" "$simd" "$runs" "$whole"
}

# tiers_prepare TIERS: decks/suites/TIER-without-contact.toml in the scratch tree for each tier,
# the tier with the contact-law quantities (erot_frac, ft_fn, sliding) removed (the checks the
# tier had before they were added).
tiers_prepare() {
  local t
  for t in $1; do
    sed -E 's/, "(erot_frac|ft_fn|sliding)"//g' "$scratch/decks/suites/$t.toml" \
      >"$scratch/decks/suites/$t-without-contact.toml"
  done
}

# tier_lines NAME OUT TIERS: `granshear validate --no-peers` with OUT/bin-NAME of each tier
# against the stored references; for the control `none` (for every mutant if
# WITHOUT_CONTACT=all) also of its without-contact variant on the same cache (its runs are
# cached apart: the series columns differ). docs/mutants/tiers_table.py reads the tier's
# verdict before the contact-law quantities from the full report (the checks of the other
# quantities) and checks on the control that they equal the without-contact run's. Prints per
# tier the summary line and every check that did not pass; the whole output is
# OUT/NAME.SUITE.txt, the report OUT/NAME-reports/SUITE/.
tier_lines() {
  local m=$1 out=$2 t s code suites
  for t in $3; do
    suites=$t
    if [ "$m" = none ] || [ "${WITHOUT_CONTACT:-}" = all ]; then suites="$t $t-without-contact"; fi
    for s in $suites; do
      set +e
      (cd "$scratch" && /usr/bin/time -f '%e s wall, %U+%S s CPU' -o "$out/$m.$s.time" \
        "$out/bin-$m" validate --suite "decks/suites/$s.toml" --no-peers \
        --cache "$out/$m-cache" --out "$out/$m-reports/$s" --jobs 2 --quiet >"$out/$m.$s.txt" 2>&1)
      code=$?
      set -e
      echo "$code" >"$out/$m.$s.exit"
      echo "$m $s (exit $code): $(head -1 "$out/$m.$s.txt")"
      grep -E '^  (FAIL|INCONCLUSIVE|ERROR|SKIPPED) ' "$out/$m.$s.txt" | sed -E 's/^  ([A-Z]+) [^[]*\[([^]]*)\] ([^:]*):.*/    \2 \3 \1/' || true
    done
  done
}
