#!/usr/bin/env bash
# The code mutants of docs/mutants/*.patch through `granshear gate`: each built as
# docs/mutants/common.sh builds it (a scratch worktree of HEAD, never this tree; its own target
# directory), then the gate on every code path (each SIMD level of this CPU, 1 and 2 threads)
# against the committed baselines. Prints one table row per mutant (columns: common.sh's
# gate_row). Usage, from the repository root: docs/mutants/run.sh [NAME...] (default every
# patch; `none` is the unmutated tree). About 3 CPU-minutes per mutant here (the rebuild and one
# gate run), and once a build of the dependencies into target/mutants/.
set -euo pipefail
. docs/mutants/common.sh
out=${GATE_OUT:-$(mktemp -d)}
names=("$@")
[ ${#names[@]} -gt 0 ] || names=($(mutant_names))
gate_header
for m in "${names[@]}"; do
  if ! build_mutant "$m" "$out"; then
    printf '| %s | build failed (%s) | | | | | |\n' "$m" "$out/$m.build"
    continue
  fi
  gate_row "$m" "$out"
done
echo "outputs in $out"
