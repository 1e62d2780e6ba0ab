#!/usr/bin/env python3
"""Opens the .vtu meshes written by write_test_meshes with VTK's own reader and checks what a VTK user
(ParaView, 3D Slicer) would rely on: counts, the "Label" / "MinDihedral" cell arrays, the "LabelPair" of every
face, positive tets and outward boundary normals.

LPS, read where and as 3D Slicer reads it (vtkMRMLModelStorageNode; mesh_io's vtu.cpp cites the lines): the
default .vtu and .faces.vtu carry no SPACE (meshio 5.0 reads no string array; Slicer then takes them as
LPS, its default; the .vtu's field data are int arrays naming the tissues), the vtu-slicer variant (<name>_slicer.vtu and its .faces.vtu) a string array SPACE = "LPS",
the legacy .vtk "SPACE=LPS" in its header line, as a vtkPolyDataReader asked IsFilePolyData reports it.

The legacy .vtk files get the same checks of the tets (they hold no faces). The order-2 meshes (box2, ball2)
must be quadratic tetrahedra (type 24) and triangles (type 22): from VTK's points and connectivity, every tet's
curved volume and its Jacobian at the vertices are positive, the curved volumes add up to volmesh's (1e-9) and
ball2's to the unit ball's (2e-4), and every triangle's mid-edge nodes are the tets' on the same edges.

Usage: /usr/bin/python3 check_vtk.py FOLDER   (FOLDER holds the .vtu, .faces.vtu, .vtk files and expected.json)
Exits 0 and prints "check_vtk: N checks passed", or non-zero with the first failure.
"""
import json
import os
import sys
from collections import Counter

import numpy as np

import tet10

# ctest runs this with Debian's python3 (tests/CMakeLists.txt), which sees python3-vtk9.
try:
    from vtkmodules.vtkCommonCore import VTK_DOUBLE, vtkCommand
    from vtkmodules.vtkCommonDataModel import VTK_QUADRATIC_TETRA, VTK_QUADRATIC_TRIANGLE, VTK_TETRA, VTK_TRIANGLE
    from vtkmodules.vtkIOLegacy import vtkPolyDataReader, vtkUnstructuredGridReader
    from vtkmodules.vtkIOXML import vtkXMLUnstructuredGridReader
    from vtkmodules.util.numpy_support import vtk_to_numpy
except ImportError:
    sys.exit("check_vtk: cannot import VTK's python bindings (Debian: apt-get install python3-vtk9)")

checks = 0


def check(condition, message):
    global checks
    if not condition:
        sys.exit(f"check_vtk: FAILED: {message}")
    checks += 1


BALL_VOLUME = 4.0 / 3.0 * np.pi  # the test ball's radius is 1 mm


def read(path):
    """The grid in `path` (XML .vtu, or legacy .vtk); any error or warning VTK reports fails the check."""
    check(os.path.exists(path), f"{path} exists")
    messages = []
    reader = vtkUnstructuredGridReader() if path.endswith(".vtk") else vtkXMLUnstructuredGridReader()
    for event in (vtkCommand.ErrorEvent, vtkCommand.WarningEvent):
        reader.AddObserver(event, lambda obj, ev: messages.append(ev))
    reader.SetFileName(path)
    reader.Update()
    check(not messages and reader.GetErrorCode() == 0, f"{path}: VTK reads it without error ({messages})")
    return reader.GetOutput()


def values(array):
    return [array.GetValue(i) for i in range(array.GetNumberOfValues())]


def check_space(grid, path):
    """The LPS marking of each kind of file, as Slicer reads it (see the docstring)."""
    fields = grid.GetFieldData()
    if path.endswith(".vtk"):
        check(fields.GetNumberOfArrays() == 0, f"{path}: no field data")
        slicer = vtkPolyDataReader()
        slicer.SetFileName(path)
        check(not slicer.IsFilePolyData(), f"{path}: not polydata")
        check("SPACE=LPS" in (slicer.GetHeader() or ""), f"{path}: header says SPACE=LPS ({slicer.GetHeader()!r})")
    elif "_slicer." in os.path.basename(path):
        space = fields.GetAbstractArray("SPACE")
        check(space is not None and space.IsA("vtkStringArray"), f"{path}: field data SPACE is a string array")
        check(space.GetNumberOfValues() == 1 and space.GetValue(0) == "LPS", f"{path}: SPACE is \"LPS\"")
        check_tissue_names(fields, path)
    else:
        check(fields.GetAbstractArray("SPACE") is None, f"{path}: no field data SPACE (meshio 5.0 cannot read the string)")
        check_tissue_names(fields, path)


def check_tissue_names(fields, path):
    """The tets' file names each tissue with an int field array (label, 3); the faces file has no field data."""
    arrays = [fields.GetAbstractArray(k) for k in range(fields.GetNumberOfArrays())]
    names = [a for a in arrays if a.GetName() != "SPACE"]
    if path.endswith(".faces.vtu"):
        check(not names, f"{path}: no field data but SPACE")
        return
    check(names and all(a.IsA("vtkIntArray") and a.GetNumberOfValues() == 2 and a.GetValue(1) == 3 for a in names),
          f"{path}: each tissue named by an int field array (label, 3)")


def cell_points(grid, c):
    ids = grid.GetCell(c).GetPointIds()
    return [grid.GetPoint(ids.GetId(k)) for k in range(ids.GetNumberOfIds())]


def sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def six_volume(p):
    return dot(sub(p[1], p[0]), cross(sub(p[2], p[0]), sub(p[3], p[0])))


def connectivity(grid, width):
    return vtk_to_numpy(grid.GetCells().GetConnectivityArray()).reshape(-1, width)


def check_curved(path, grid, expected, name):
    """Order 2: the curved volumes and vertex Jacobians of the quadratic tets, from VTK's points and cells."""
    nodes = vtk_to_numpy(grid.GetPoints().GetData())[connectivity(grid, 10)]
    volumes = tet10.curved_volumes(nodes)
    corners = tet10.corner_jacobians(nodes)
    check(volumes.min() > 0 and corners.min() > 0,
          f"{path}: {int(np.sum(volumes <= 0))} tets with a non-positive curved volume, "
          f"{int(np.sum(corners.min(axis=1) <= 0))} with a non-positive Jacobian at a vertex")
    total, want = float(volumes.sum()), expected["curved_volume_mm3"]
    check(abs(total - want) <= 1e-9 * want, f"{path}: the curved tets hold {total:.15g} mm^3, volmesh computed {want:.15g}")
    if name.startswith("ball"):
        check(abs(total - BALL_VOLUME) <= 2e-4 * BALL_VOLUME,
              f"{path}: the curved ball holds {total:.9g} mm^3, the unit ball {BALL_VOLUME:.9g}")


def check_mesh(folder, name, expected, extension=".vtu"):
    path = os.path.join(folder, name + extension)
    grid = read(path)
    n = grid.GetNumberOfCells()
    quadratic = expected["order"] == 2
    check(grid.GetNumberOfPoints() == expected["nodes"],
          f"{path}: {grid.GetNumberOfPoints()} points, expected {expected['nodes']}")
    check(n == expected["tets"], f"{path}: {n} cells, expected {expected['tets']} tets")
    cell_type, type_name = (VTK_QUADRATIC_TETRA, "VTK_QUADRATIC_TETRA") if quadratic else (VTK_TETRA, "VTK_TETRA")
    check(all(grid.GetCellType(c) == cell_type for c in range(n)), f"{path}: every cell is a {type_name}")
    if quadratic:
        check_curved(path, grid, expected, name)
    check(grid.GetPoints().GetDataType() == VTK_DOUBLE, f"{path}: points are Float64")

    labels = grid.GetCellData().GetArray("Label")
    check(labels is not None, f"{path}: cell array Label exists")
    check(labels.GetNumberOfComponents() == 1 and labels.GetNumberOfTuples() == n,
          f"{path}: Label has one value per cell")
    per_label = {str(label): count for label, count in Counter(values(labels)).items()}
    check(per_label == expected["tets_per_label"],
          f"{path}: tets per label {per_label}, expected {expected['tets_per_label']}")

    dihedral = grid.GetCellData().GetArray("MinDihedral")
    check(dihedral is not None, f"{path}: cell array MinDihedral exists")
    check(dihedral.GetNumberOfTuples() == n, f"{path}: MinDihedral has one value per cell")
    check(all(0 < a <= 90 for a in values(dihedral)), f"{path}: MinDihedral values are angles in (0, 90] degrees")

    check_space(grid, path)

    # VTK's node order for a linear tetrahedron: det(v1 - v0, v2 - v0, v3 - v0) > 0 (an order-2 one's vertices too).
    inverted = [c for c in range(n) if six_volume(cell_points(grid, c)[:4]) <= 0]
    check(not inverted, f"{path}: {len(inverted)} tets with non-positive volume (first: {inverted[:1]})")
    return grid


def check_faces(folder, name, expected, mesh):
    path = os.path.join(folder, name + ".faces.vtu")
    grid = read(path)
    n = grid.GetNumberOfCells()
    quadratic = expected["order"] == 2
    check(n == expected["faces"], f"{path}: {n} cells, expected {expected['faces']} faces")
    cell_type, type_name = (VTK_QUADRATIC_TRIANGLE, "VTK_QUADRATIC_TRIANGLE") if quadratic else (VTK_TRIANGLE, "VTK_TRIANGLE")
    check(all(grid.GetCellType(c) == cell_type for c in range(n)), f"{path}: every cell is a {type_name}")
    if quadratic:
        # The faces file shares the mesh's points, so its triangles' nodes are the tets' node ids.
        wrong = tet10.face_edge_mismatches(connectivity(mesh, 10), connectivity(grid, 6))
        check(wrong == 0, f"{path}: {wrong} mid-edge nodes of triangles are not the tets' nodes on the same edges")
    pairs = grid.GetCellData().GetArray("LabelPair")
    check(pairs is not None, f"{path}: cell array LabelPair exists")
    check(pairs.GetNumberOfComponents() == 2 and pairs.GetNumberOfTuples() == n,
          f"{path}: LabelPair has 2 components per cell")
    pair_of = [(int(pairs.GetComponent(c, 0)), int(pairs.GetComponent(c, 1))) for c in range(n)]
    per_pair = {f"{a}_{b}": count for (a, b), count in Counter(pair_of).items()}
    check(per_pair == expected["face_pairs"],
          f"{path}: faces per label pair {per_pair}, expected {expected['face_pairs']}")
    inside = grid.GetCellData().GetArray("Label")
    check(inside is not None and values(inside) == [a for a, _ in pair_of],
          f"{path}: Label is the inside label of LabelPair")
    check_space(grid, path)

    # A face's normal points from its inside label to its outside one: away from the centroid of the inside
    # label's tets, for these convex tissues, on the outer boundary.
    centroid_of = {}
    labels = mesh.GetCellData().GetArray("Label")
    for c in range(mesh.GetNumberOfCells()):
        label = labels.GetValue(c)
        s, count = centroid_of.get(label, ((0.0, 0.0, 0.0), 0))
        p = cell_points(mesh, c)[:4]
        centre = tuple(sum(q[k] for q in p) / 4 for k in range(3))
        centroid_of[label] = (tuple(s[k] + centre[k] for k in range(3)), count + 1)
    wrong = 0
    for c in range(n):
        if pair_of[c][1] != 0:
            continue
        s, count = centroid_of[pair_of[c][0]]
        centre = tuple(s[k] / count for k in range(3))
        a, b, d = cell_points(grid, c)[:3]
        normal = cross(sub(b, a), sub(d, a))
        wrong += dot(normal, sub(a, centre)) <= 0
    check(wrong == 0, f"{path}: {wrong} boundary faces whose normal points into their tissue")


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: check_vtk.py FOLDER")
    folder = sys.argv[1]
    check(os.path.exists(os.path.join(folder, "expected.json")),
          f"{folder}/expected.json exists (written by write_test_meshes)")
    with open(os.path.join(folder, "expected.json")) as f:
        expected = json.load(f)
    for name in ("box", "ball", "box2", "ball2"):
        for variant in (name, f"{name}_slicer"):
            mesh = check_mesh(folder, variant, expected[name])
            check_faces(folder, variant, expected[name], mesh)
        check_mesh(folder, name, expected[name], ".vtk")
    print(f"check_vtk: {checks} checks passed")


if __name__ == "__main__":
    main()
