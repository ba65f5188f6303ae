#!/usr/bin/env bash
# The code mutants of docs/mutants/*.patch: each patch is applied to a scratch worktree of HEAD
# (never to this tree), the binary is built there into target/mutants/ (its own target
# directory: cargo names a workspace crate's build by its path relative to the workspace root,
# so with this tree's target/release a later build here would reuse the last mutant's crates),
# and `granshear gate` runs with it on every code path (each
# SIMD level of this CPU, 1 and 2 threads) against the committed baselines. Prints one table row
# per mutant: which layers failed (statistical = "vs baseline: ..." checks, trajectory, SIMD
# bits = a narrower SIMD level differing from the widest, runs = a run that failed) and the
# gate's exit status. Usage, from the repository root: docs/mutants/run.sh [NAME...]
# (default every patch). About 3 CPU-minutes per mutant here (the rebuild and one gate run),
# and once a build of the dependencies into target/mutants/.
set -euo pipefail
root=$(pwd)
scratch=${SCRATCH:-$root/../$(basename "$root")-scratch}
export CARGO_TARGET_DIR=${MUTANTS_TARGET_DIR:-$root/target/mutants}
out=$(mktemp -d)
[ -d "$scratch" ] || git worktree add --detach "$scratch" HEAD >/dev/null
names=("$@")
[ ${#names[@]} -gt 0 ] || names=($(cd docs/mutants && ls *.patch | sed 's/\.patch$//'))
printf '| mutant | statistical layer | trajectory | SIMD bits | runs failed | whole gate (exit) |\n|---|---|---|---|---|---|\n'
for m in "${names[@]}"; do
  (cd "$scratch" && git checkout -q -- . && git apply "$root/docs/mutants/$m.patch")
  if ! (cd "$scratch" && cargo build --release --bin granshear >"$out/$m.build" 2>&1); then
    printf '| %s | build failed | | | | |\n' "$m"
    (cd "$scratch" && git checkout -q -- .)
    continue
  fi
  cp "$CARGO_TARGET_DIR/release/granshear" "$out/bin-$m"
  (cd "$scratch" && git checkout -q -- .)
  set +e
  (cd "$scratch" && "$out/bin-$m" gate --json --quiet --work "$out/w-$m" >"$out/$m.json" 2>"$out/$m.err")
  code=$?
  set -e
  if [ ! -s "$out/$m.json" ]; then
    printf '| %s | gate error (exit %s): %s | | | | |\n' "$m" "$code" "$(tail -1 "$out/$m.err")"
    continue
  fi
  paths=$(jq '[.scenes[] | .path] | unique | length' "$out/$m.json")
  stat=$(jq -r '[.scenes[] | .scene as $s | .failures[] | select(startswith("vs baseline:")) | "\($s) \(.[13:] | split(" (")[0])"] | group_by(.) | map("\(.[0]) (\(length) of '"$paths"' paths)") | if length == 0 then "not caught" else join("; ") end' "$out/$m.json")
  traj=$(jq -r '[.scenes[] | select(any(.failures[]; startswith("trajectory:"))) | .scene] | unique | if length == 0 then "not caught" else "caught (" + join(", ") + ")" end' "$out/$m.json")
  simd=$(jq -r '[.scenes[] | select(any(.failures[]; test("differ from the widest SIMD"))) | "\(.scene) \(["scalar", "avx2", "avx512"][.path.simd])/\(.path.threads)t"] | if length == 0 then "-" else join(", ") end' "$out/$m.json")
  runs=$(jq -r '[.scenes[] | select((.run_failures | length) > 0) | "\(.scene) \(["scalar", "avx2", "avx512"][.path.simd])/\(.path.threads)t"] | if length == 0 then "-" else join(", ") end' "$out/$m.json")
  whole=$([ "$code" = 1 ] && echo "caught ($code)" || echo "NOT caught ($code)")
  printf '| %s | %s | %s | %s | %s | %s |\n' "$m" "$stat" "$traj" "$simd" "$runs" "$whole"
done
rm -rf "$out"
