#!/usr/bin/env bash
# The named physics mutants that `granshear gate --inject` can apply without rebuilding: for
# each, one gate run (widest SIMD level, one thread: the baselines' path) against the committed
# baselines, and which layer caught it. "statistical" = a steady-mean or onset check against the
# baseline ensemble ("vs baseline: ..."); "trajectory" = the short-horizon layer; "whole gate"
# = the gate's exit status. One try per mutant on the committed seeds; the rates over
# independent tries come from tests/gate_power_rates.rs (docs/MUTANTS.md). Run from the repository root after
# `cargo build --release`; about 25 s of CPU per mutant.
set -euo pipefail
bin=${GRANSHEAR:-target/release/granshear}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
printf '| mutant | statistical layer | trajectory layer | whole gate (exit) |\n|---|---|---|---|\n'
for m in kt-scale=1.2 en=0.6 mu=0.25 no-tangent-projection no-le-velocity-shift wrong-meff dashpot-wrong-mass cap-spring-only torque-j-sign kt-default-1-3 le-offset-late sxz-sign; do
  set +e
  "$bin" gate --inject "$m" --simd widest --threads 1 --json --quiet --work "$work/$m" >"$work/$m.json"
  code=$?
  set -e
  stat=$(jq -r '[.scenes[] | .scene as $s | .failures[] | select(startswith("vs baseline:")) | "\($s): \(.[13:] | split(" (")[0])"] | if length == 0 then "not caught" else join("; ") end' "$work/$m.json")
  traj=$(jq -r '[.scenes[] | select(any(.failures[]; startswith("trajectory:"))) | .scene] | if length == 0 then "not caught" else "caught (" + join(", ") + ")" end' "$work/$m.json")
  whole=$([ "$code" = 1 ] && echo "caught ($code)" || echo "NOT caught ($code)")
  printf '| %s | %s | %s | %s |\n' "$m" "$stat" "$traj" "$whole"
done
