#!/usr/bin/env python3
"""Coordination number of every frame of a granshear dump, as OVITO computes it.

    python3 ovito_coordination.py RUN/dump.lammpstrj CUTOFF

OVITO's Python module (`pip install ovito`) reads the LAMMPS dump with its own file reader
(the triclinic cell, the column mapping) and its CoordinationAnalysisModifier counts the
neighbours within CUTOFF (the particle diameter: two monodisperse spheres touch when their
centres are closer than d) under the cell's periodic boundaries. Prints one line per frame:
`timestep mean_coordination particles xz_tilt`. Used by the engine's dump test to check the
dump against the series' Z.
"""

import sys

import numpy

from ovito.io import import_file
from ovito.modifiers import CoordinationAnalysisModifier


def main():
    path, cutoff = sys.argv[1], float(sys.argv[2])
    pipeline = import_file(path)
    pipeline.modifiers.append(CoordinationAnalysisModifier(cutoff=cutoff, number_of_bins=10))
    for frame in range(pipeline.source.num_frames):
        data = pipeline.compute(frame)
        z = numpy.asarray(data.particles["Coordination"])
        step = data.attributes["Timestep"]
        xz = data.cell[0, 2]
        print(f"{step} {z.mean():.12f} {len(z)} {xz:.12f}")


if __name__ == "__main__":
    main()
