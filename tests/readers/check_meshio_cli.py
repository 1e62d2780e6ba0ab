#!/usr/bin/env python3
"""meshio reads the files the `volmesh` command writes from an image, unmodified (check_meshio does the same
for write_test_meshes' meshes; its docstring says what meshio 5.0 does not read and why).

Usage: /usr/bin/python3 check_meshio_cli.py VOLMESH WORKDIR

Writes a 24^3 label map (1 mm voxels in a rotated, offset LPS frame: label 1 a ball of radius 8 mm, label 2 a
ball of radius 3.5 mm inside it, as tests/cli_lib.sh's make_labels), meshes it twice with `volmesh mesh`:
order 1 to x.vtu x.vtk x.msh x.mesh x.inp x.stl x.ply and each tissue's surf/{label}.stl .ply .obj .vtp, and
order 2 to y.vtu y.vtk y.msh y.mesh y.inp. Each file meshio reads must hold the run report's counts: the points
(order 2: the vertices and one node per edge), the tets, the tets per label, the boundary and interface
triangles (per label pair in the .faces.vtu, per inside and outside label in the .ply), each tissue's triangles
(per label across them in its .ply), and for order 2 the report's curved volume from meshio's nodes (tet10.py).
The .vtp has no meshio reader, and meshio reads no order-2 .mesh (TrianglesP2): both are checked to be so.
Exits 0 and prints "check_meshio_cli: N checks passed", or 1 listing the failures.
"""
import collections
import json
import math
import os
import shutil
import subprocess
import sys

import check_meshio as cm
import tet10

NAME = "check_meshio_cli"


def write_labels(path):
    n = 24
    data = bytearray()
    for k in range(n):
        for j in range(n):
            for i in range(n):
                d = math.dist((i, j, k), (11.5, 11.5, 11.5))
                data.append(2 if d < 3.5 else 1 if d < 8 else 0)
    with open(path, "wb") as f:
        f.write(b"NRRD0004\ntype: uint8\ndimension: 3\nspace: left-posterior-superior\nsizes: 24 24 24\n"
                b"space directions: (0.8,0.6,0) (-0.6,0.8,0) (0,0,1)\nspace origin: (10,-20,30)\nencoding: raw\n\n")
        f.write(bytes(data))


def run(volmesh, args):
    result = subprocess.run([volmesh, "mesh", *args, "--quiet"], capture_output=True, text=True)
    if result.returncode != 0:
        sys.exit(f"{NAME}: volmesh mesh {' '.join(args)}: exit {result.returncode}: {result.stderr.strip()}")


def read(folder, file):
    """meshio.read (check_meshio's), its failure naming the file."""
    try:
        return cm.read(os.path.join(folder, file))
    except Exception as error:
        raise RuntimeError(f"{file}: {type(error).__name__}: {error}") from None


class Run:
    """What a run's report says its files must hold."""

    def __init__(self, report_path):
        with open(report_path) as f:
            r = json.load(f)
        self.order = 2 if r.get("order2") else 1
        self.points = r["vertices"] + (r["order2"]["edges"] if self.order == 2 else 0)
        self.tets = r["tets"]
        self.faces = r["faces"]
        self.tets_per_label = {int(label): v["tets"] for label, v in r["check"]["labels"].items()}
        self.curved_volume = r["order2"]["curved_volume_mm3"] if self.order == 2 else None
        self.tetra = "tetra10" if self.order == 2 else "tetra"
        self.triangle = "triangle6" if self.order == 2 else "triangle"


def check_volume(checks, file, mesh, run):
    """The curved volume of the tets from meshio's nodes is the report's: the nodes come back in their order."""
    if run.order != 2:
        return
    tets = [data for _, data in cm.cells_of(mesh, "tetra10")]
    volume = float(tet10.curved_volumes(cm.np.asarray(mesh.points)[cm.np.concatenate(tets)]).sum()) if tets else 0.0
    checks.true(f"{file}: curved volume {volume:.12g}, the report's {run.curved_volume:.12g}",
                abs(volume - run.curved_volume) <= 1e-9 * run.curved_volume)


def check_volume_file(checks, folder, file, run, label_key):
    """A volume mesh: points, tets, tets per label (from `label_key`, or the .inp's element sets)."""
    mesh = read(folder, file)
    checks.equal(f"{file} points", len(mesh.points), run.points)
    checks.equal(f"{file} tets", cm.count_cells(mesh, run.tetra), run.tets)
    if label_key:
        checks.equal(f"{file} {label_key} per tet", cm.value_counts(mesh, label_key, run.tetra), run.tets_per_label)
    else:
        sets = {key: sum(len(ids) for ids in blocks) for key, blocks in mesh.cell_sets.items()}
        checks.equal(f"{file} element sets", sets, {f"label_{label}": n for label, n in run.tets_per_label.items()})
    check_volume(checks, file, mesh, run)
    return mesh


def check_order1(checks, folder, run):
    for file, key in (("x.vtu", "Label"), ("x.vtk", "Label"), ("x.msh", "gmsh:physical"), ("x.mesh", "medit:ref"), ("x.inp", None)):
        mesh = check_volume_file(checks, folder, file, run, key)
        if file.endswith((".msh", ".mesh")):
            checks.equal(f"{file} triangles", cm.count_cells(mesh, "triangle"), run.faces)
    faces = read(folder, "x.faces.vtu")
    checks.equal("x.faces.vtu triangles", cm.count_cells(faces, "triangle"), run.faces)
    pairs = cm.value_counts(faces, "LabelPair", "triangle")
    checks.true(f"x.faces.vtu LabelPair: inside < outside or outside 0, of the mesh's labels ({pairs})",
                all(a in run.tets_per_label and (b == 0 or a < b) for a, b in pairs))
    for file in ("x.stl", "x.ply"):
        mesh = read(folder, file)
        checks.equal(f"{file} triangles", cm.count_cells(mesh, "triangle"), run.faces)
    ply = read(folder, "x.ply")
    for key, side in (("inside_label", 0), ("outside_label", 1)):
        per_side = collections.Counter()
        for pair, n in pairs.items():
            per_side[pair[side]] += n
        checks.equal(f"x.ply {key} per triangle", cm.value_counts(ply, key, "triangle"), dict(per_side))

    for label in run.tets_per_label:
        # A tissue's surface: every face with the label on one side; across it, the label on the other.
        across = collections.Counter()
        for (a, b), n in pairs.items():
            if label in (a, b):
                across[b if a == label else a] += n
        for extension in (".stl", ".ply", ".obj"):
            file = f"surf/{label}{extension}"
            mesh = read(folder, file)
            checks.equal(f"{file} triangles", cm.count_cells(mesh, "triangle"), sum(across.values()))
            if extension == ".ply":
                checks.equal(f"{file} neighbour per triangle", cm.value_counts(mesh, "neighbour", "triangle"), dict(across))
        vtp = os.path.join(folder, f"surf/{label}.vtp")
        checks.true(f"surf/{label}.vtp written, and meshio has no .vtp reader (it has one now: read it too)",
                    os.path.getsize(vtp) > 0 and ".vtp" not in cm.meshio.extension_to_filetypes)


def check_order2(checks, folder, run):
    for file, key in (("y.vtu", "Label"), ("y.vtk", "Label"), ("y.msh", "gmsh:physical"), ("y.inp", None)):
        mesh = check_volume_file(checks, folder, file, run, key)
        if file.endswith(".msh"):
            checks.equal(f"{file} triangle6", cm.count_cells(mesh, "triangle6"), run.faces)
    faces = read(folder, "y.faces.vtu")
    checks.equal("y.faces.vtu triangle6", cm.count_cells(faces, "triangle6"), run.faces)
    checks.true("y.mesh: meshio stops at its P2 keyword, as check_meshio's docstring says (it reads it now: check it)",
                cm.medit_keyword_refused(os.path.join(folder, "y.mesh")))


def main():
    if len(sys.argv) != 3:
        sys.exit(f"usage: {NAME}.py VOLMESH WORKDIR")
    volmesh, folder = sys.argv[1], sys.argv[2]
    shutil.rmtree(folder, ignore_errors=True)
    os.makedirs(os.path.join(folder, "surf"))
    image = os.path.join(folder, "seg.nrrd")
    write_labels(image)
    out = lambda name: os.path.join(folder, name)  # noqa: E731
    run(volmesh, [image, *sum((["-o", out(f"x{e}")] for e in (".vtu", ".vtk", ".msh", ".mesh", ".inp", ".stl", ".ply")), []),
                  *sum((["-o", out(f"surf/{{label}}{e}")] for e in (".stl", ".ply", ".obj", ".vtp")), [])])
    run(volmesh, [image, "--order", "2", *sum((["-o", out(f"y{e}")] for e in (".vtu", ".vtk", ".msh", ".mesh", ".inp")), [])])

    checks = cm.Checks()
    for step, report in ((check_order1, "x.report.json"), (check_order2, "y.report.json")):
        try:
            step(checks, folder, Run(out(report)))
        except Exception as error:  # a reader failing on a file is a finding, reported with the others
            checks.failed.append(f"{step.__name__}: meshio could not read {error}")
    return checks.summary(NAME)


if __name__ == "__main__":
    sys.exit(main())
