#!/bin/bash
# usage: ens.sh TAG STRAIN N seeds...
set -e
G=${GRANSHEAR:-granshear}
REPO=${REPO:-$(cd "$(dirname "$0")/../../../.." && pwd)}
TAG=$1; STRAIN=$2; N=$3; shift 3
for s in "$@"; do
  d=${OUT:-.}/$TAG/s$s; mkdir -p $d
  sed -e "s/^seed = .*/seed = $s/" -e "s/^strain = .*/strain = $STRAIN/" -e "s/^count = .*/count = $N/" -e "s/^name = .*/name = \"fl_${TAG}_$s\"/" $REPO/decks/suites/scenes/ci_le_nu058.toml > $d/scene.toml
  [ -f $d/specimen.json ] || $G prepare --quiet --threads 1 --out $d/specimen.json $d/scene.toml > $d/prep.log 2>&1
  [ -f $d/gs/series.csv ] || { /usr/bin/time -f "%U user %e wall" $G run --quiet --threads 1 --specimen $d/specimen.json --out $d/gs $d/scene.toml > $d/gs.log 2>&1; }
  [ -f $d/lmp/series.csv ] || { /usr/bin/time -f "%U user %e wall" $G external --quiet --code lammps --from specimen --specimen $d/specimen.json --out $d/lmp $d/scene.toml > $d/lmp.log 2>&1; }
  echo "seed $s done $(date +%T)"
done
