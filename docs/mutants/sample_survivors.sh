#!/usr/bin/env bash
# The 17 mutants of the cargo-mutants sample of the other physics modules (docs/MUTANTS.md,
# `--shard 0/20` at 9f4a5e0) that the engine's tests missed, as cargo-mutants names them on the
# tree where the tests that kill them were added (line numbers move with the code: re-map them
# before using this on a later tree), run against the engine's unit tests and `tests/units.rs`.
# cargo-mutants 27.1.0's `--re` selects every field deletion of a struct expression when it
# matches one, so the syz deletion brings the other 16 fields of observe's Sample along.
# Usage, from the repository root: docs/mutants/sample_survivors.sh OUT_DIR (then
# docs/mutants/cargo_mutants_tally.py OUT_DIR). About 15 s of rebuild per mutant, and once a
# build of the dependencies into $CARGO_TARGET_DIR (default /tmp/cmut-survivors-target).
set -euo pipefail
out=${1:?usage: sample_survivors.sh OUT_DIR}
names=(
  'crates/engine/src/observe.rs:145:36: replace - with + in Observer::measure_impl'
  'crates/engine/src/observe.rs:149:31: replace * with + in Observer::measure_impl'
  'crates/engine/src/observe.rs:152:24: replace * with + in Observer::measure_impl'
  'crates/engine/src/observe.rs:212:13: delete field syz from struct Sample expression in Observer::measure_impl'
  'crates/engine/src/observe.rs:213:30: replace / with % in Observer::measure_impl'
  'crates/engine/src/observe.rs:314:15: replace += with *= in contact_sums'
  'crates/engine/src/observe.rs:316:35: replace * with / in contact_sums'
  'crates/engine/src/observe.rs:318:27: replace * with / in contact_sums'
  'crates/engine/src/observe.rs:332:39: replace / with * in contact_sums'
  'crates/engine/src/prepare.rs:72:38: replace - with / in rsa_cell'
  'crates/engine/src/prepare.rs:103:63: replace + with * in rsa'
  'crates/engine/src/prepare.rs:288:32: replace * with / in random_gas_threads'
  'crates/engine/src/prepare.rs:333:34: replace + with * in random_gas_threads'
  'crates/engine/src/prepare.rs:392:27: replace * with / in stage_steps'
  'crates/engine/src/prepare.rs:508:49: replace / with * in prepare_loop'
  'crates/engine/src/prepare.rs:546:26: replace * with + in prepare_loop'
  'crates/engine/src/boundary.rs:49:9: replace SimBox::image_vel_shift -> f64 with 1.0'
)
args=()
for n in "${names[@]}"; do
  args+=(--re "^$(printf '%s' "$n" | sed 's/[][\.*^$+?(){}|/]/\\&/g')\$")
done
export CARGO_TARGET_DIR=${CARGO_TARGET_DIR:-/tmp/cmut-survivors-target}
export CARGO_PROFILE_RELEASE_INCREMENTAL=true CARGO_PROFILE_RELEASE_DEBUG=false
exec nice -n 10 cargo mutants -p granshear-engine \
  -f crates/engine/src/boundary.rs -f crates/engine/src/observe.rs -f crates/engine/src/prepare.rs \
  "${args[@]}" -j 1 --timeout 120 --build-timeout 600 --profile release -o "$out" \
  -- --lib --test units
