#!/usr/bin/env python3
"""Mesh an array made in numpy (two nested tissues) and plot the quality histogram of its tets.

    PYTHONPATH=build/python python3 pipelines/python/examples/quality_histogram.py quality.png

The smallest dihedral angle of each tet is computed here from mesh.points and mesh.tets, to show that the
arrays are all one needs; mesh.quality() has volmesh's own histograms.
"""
import sys

import matplotlib

matplotlib.use("Agg")  # files only, no display needed
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import volmesh  # noqa: E402


def min_dihedral_deg(points, tets):
    """Each tet's smallest dihedral angle: between the normals of the two faces at each of its 6 edges."""
    p = points[tets[:, :4]]
    smallest = np.full(len(tets), 180.0)
    for a, b in ((0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)):
        c, d = (k for k in range(4) if k not in (a, b))
        edge = p[:, b] - p[:, a]
        n1 = np.cross(edge, p[:, c] - p[:, a])
        n2 = np.cross(edge, p[:, d] - p[:, a])
        cosine = np.einsum("ij,ij->i", n1, n2) / (np.linalg.norm(n1, axis=1) * np.linalg.norm(n2, axis=1))
        smallest = np.minimum(smallest, np.degrees(np.arccos(np.clip(cosine, -1, 1))))
    return smallest


def main():
    output = sys.argv[1] if len(sys.argv) > 1 else "quality.png"
    # A 60 x 60 x 50 image of 0.8 mm voxels: an ellipsoid (label 1) inside a larger one (label 2).
    i, j, k = np.indices((60, 60, 50), dtype=np.float64) * 0.8
    r2 = ((i - 24) / 18) ** 2 + ((j - 24) / 14) ** 2 + ((k - 20) / 12) ** 2
    labels = np.zeros(r2.shape, np.uint8, order="F")  # Fortran order: volmesh reads it in place
    labels[r2 < 1] = 2
    labels[r2 < 0.35] = 1
    mesh = volmesh.mesh(labels, spacing=(0.8, 0.8, 0.8), tissues={1: "inner", 2: "outer"})
    angles = min_dihedral_deg(mesh.points, mesh.tets)
    print(f"{mesh!r}")
    print(f"smallest dihedral angle: min {angles.min():.1f} deg, median {np.median(angles):.1f} deg "
          f"(volmesh's report: min {mesh.report['quality']['min_dihedral_deg']:.1f} deg)")
    figure, axes = plt.subplots(figsize=(6, 3.5))
    for label, name in mesh.tissues.items():
        axes.hist(angles[mesh.tet_labels == label], bins=36, range=(0, 90), alpha=0.6, label=name)
    axes.set_xlabel("smallest dihedral angle of a tet (deg)")
    axes.set_ylabel("tets")
    axes.legend()
    figure.tight_layout()
    figure.savefig(output, dpi=100)
    print(f"wrote {output}")


if __name__ == "__main__":
    main()
