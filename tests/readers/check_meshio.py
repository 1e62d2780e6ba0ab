#!/usr/bin/env python3
"""Opens every file write_test_meshes writes with meshio (Debian 12's python3-meshio, 5.0) and checks that it
finds what expected.json says. meshio must read each file unmodified: one it cannot read is a failure.

Usage: /usr/bin/python3 check_meshio.py FOLDER   (FOLDER written by write_test_meshes)

For each mesh (box, ball, and box2, ball2 of order 2):
- .vtu, .faces.vtu, .vtk, .msh (4.1 ASCII, 4.1 binary, 2.2 ASCII), .mesh, .inp: the point and tet counts, the
  tets per label from the format's label data ("Label" in .vtu and .vtk, "gmsh:physical" in .msh, "medit:ref"
  in .mesh, the element sets in .inp), and the triangles per label pair where the format keeps them
  (.faces.vtu LabelPair, .msh physical groups, .mesh triangle refs);
- .stl and .ply of the boundary and interface triangles: their points and triangles, and the .ply's
  triangles per inside and per outside label;
- each tissue's closed surface, <name>_tissue_<label>.stl .ply .obj: its points and triangles, and the .ply's
  triangles per label across them (neighbour).

What meshio 5.0 does not read, each checked to be so, so that this list stays true (the day meshio reads one,
the check fails saying so, and the file joins the ones above):
- FEBio .feb and VTK XML PolyData .vtp (the tissue surfaces' fourth format): meshio has no reader for either
  (neither extension is in meshio.extension_to_filetypes). check_febio and check_vtk_surfaces read them.
- The order-2 .mesh (box2, ball2), the one file of a format meshio reads that it cannot: meshio's ASCII Medit
  reader knows no TrianglesP2 or TetrahedraP2. It refuses every keyword that is not all letters
  (meshio/medit/_medit.py lines 201-202, `if not items[0].isalpha(): raise ReadError()`, at volmesh's first P2
  section), and its keyword table (lines 176-185) has no P2 element either. They are standard libMeshb keywords
  (GmfTrianglesP2 and GmfTetrahedraP2 in meshio's own medit/_medit_internal.py, lines 33 and 39), which Gmsh
  reads (check_gmsh): meshio lacks them, volmesh writes nothing non-standard.
- The vtu-slicer variant (<name>_slicer.vtu), written for 3D Slicer alone: its field data SPACE is a string
  array, the one form Slicer reads from a .vtu, and meshio's VTU reader reads numeric arrays only (meshio issue
  #1370; vtu/_vtu.py line 245 for appended data, line 533 otherwise). The default .vtu, checked above, is the
  same file without it.

The order-2 meshes (box2, ball2) must come back as tetra10 and triangle6 cells in meshio's (VTK's) node order:
from the nodes meshio gives, the curved volume of the tets (tet10.py) must be volmesh's to 1e-9, that of ball2
the unit ball's to 2e-4 (its straight-sided tets are 2.5 % short: a mid-edge node in a wrong slot is off by far
more), and every triangle6's mid-edge nodes must be those of the same edges in the tets.
"""
import collections
import contextlib
import io
import json
import linecache
import os
import sys
import traceback
import warnings

import tet10

try:
    import meshio
    import numpy as np
except ImportError:
    # ctest runs this with Debian's python3 (tests/CMakeLists.txt), which sees python3-meshio.
    sys.exit(f"check_meshio: meshio and numpy are not installed for {sys.executable} (Debian: python3-meshio)")

# meshio's readers trip numpy deprecation warnings that say nothing about the files.
warnings.filterwarnings("ignore", category=FutureWarning)
warnings.filterwarnings("ignore", category=DeprecationWarning)

NAME = "check_meshio"


def read(path):
    """meshio.read without the blank lines some of its readers print. meshio 5.0 prints its reader's error and
    calls sys.exit(1) when a file cannot be read: that becomes an exception here, with the reader's message."""
    out = io.StringIO()
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(out):
            return meshio.read(path)
    except SystemExit:
        raise RuntimeError(out.getvalue().strip().replace("\n", "; ")) from None


class Checks:
    def __init__(self):
        self.passed = 0
        self.failed = []

    def equal(self, what, found, expected):
        if found == expected:
            self.passed += 1
        else:
            self.failed.append(f"{what}: found {found!r}, expected {expected!r}")

    def true(self, what, condition):
        if condition:
            self.passed += 1
        else:
            self.failed.append(what)

    def summary(self, name):
        """Prints every failure and the counts; the exit status: 1 if a check failed."""
        for failure in self.failed:
            print(f"{name}: FAILED: {failure}")
        if self.failed:
            print(f"{name}: {self.passed} checks passed, {len(self.failed)} failed")
            return 1
        print(f"{name}: {self.passed} checks passed")
        return 0


def cells_of(mesh, cell_type):
    """The connectivity blocks of one cell type, with their index among mesh.cells."""
    return [(i, block.data) for i, block in enumerate(mesh.cells) if block.type == cell_type]


def count_cells(mesh, cell_type):
    return sum(len(data) for _, data in cells_of(mesh, cell_type))


def value_counts(mesh, key, cell_type):
    """How many cells of `cell_type` have each value of cell data `key` (rows counted as tuples)."""
    counts = collections.Counter()
    for i, _ in cells_of(mesh, cell_type):
        for value in np.asarray(mesh.cell_data[key][i]).tolist():
            counts[tuple(value) if isinstance(value, list) else value] += 1
    return dict(counts)


class Expected:
    def __init__(self, entry):
        # Points of the files: the vertices, then an order-2 mesh's mid-edge nodes.
        self.points = entry["nodes"]
        self.order = entry["order"]
        self.tetra = "tetra10" if self.order == 2 else "tetra"
        self.triangle = "triangle6" if self.order == 2 else "triangle"
        self.curved_volume = entry.get("curved_volume_mm3")
        self.tets = entry["tets"]
        self.faces = entry["faces"]
        self.face_vertices = entry["face_vertices"]
        self.tissues = {int(k): v for k, v in entry["tissues"].items()}
        self.tets_per_label = {int(k): v for k, v in entry["tets_per_label"].items()}
        self.names = {int(k): v for k, v in entry["label_names"].items()}
        # Increasing (inside, outside), the order of face_label_pairs() in volmesh.
        self.pairs = sorted((tuple(int(x) for x in k.split("_")), v) for k, v in entry["face_pairs"].items())

    def label_name(self, label):
        return "outside" if label == 0 else self.names.get(label, f"label_{label}")

    def pair_name(self, pair):
        return f"{self.label_name(pair[0])}_{self.label_name(pair[1])}"


BALL_VOLUME = 4.0 / 3.0 * np.pi  # the test ball's radius is 1 mm


def check_curved(checks, what, mesh, e, name):
    """Order 2: the tets' curved volume from meshio's nodes, and the triangle6 mid-edge nodes against the tets'."""
    if e.order != 2:
        return
    tets = np.concatenate([data for _, data in cells_of(mesh, "tetra10")])
    volumes = tet10.curved_volumes(np.asarray(mesh.points)[tets])
    checks.true(f"{what}: every tetra10 has a positive curved volume (min {volumes.min():.3g})", volumes.min() > 0)
    checks.true(f"{what}: curved volume {volumes.sum():.15g} is volmesh's {e.curved_volume:.15g}",
                abs(volumes.sum() - e.curved_volume) <= 1e-9 * e.curved_volume)
    if name.startswith("ball"):
        checks.true(f"{what}: curved volume {volumes.sum():.9g} is the unit ball's {BALL_VOLUME:.9g} to 2e-4",
                    abs(volumes.sum() - BALL_VOLUME) <= 2e-4 * BALL_VOLUME)
    triangles = [data for _, data in cells_of(mesh, "triangle6")]
    if triangles:
        wrong = tet10.face_edge_mismatches(tets, np.concatenate(triangles))
        checks.equal(f"{what}: triangle6 mid-edge nodes that are not their edge's node in the tets", wrong, 0)


def check_vtu(checks, folder, name, e):
    path = os.path.join(folder, f"{name}.vtu")
    mesh = read(path)
    checks.equal(f"{name}.vtu points", len(mesh.points), e.points)
    checks.equal(f"{name}.vtu tets", count_cells(mesh, e.tetra), e.tets)
    checks.equal(f"{name}.vtu Label per tet", value_counts(mesh, "Label", e.tetra), e.tets_per_label)
    # Tissue names as field data in meshio's physical-name form, the same as the .msh gives.
    names = {key: [int(x) for x in value] for key, value in mesh.field_data.items()}
    for label in e.tets_per_label:
        checks.equal(f"{name}.vtu field data of label {label}", names.get(e.label_name(label)), [label, 3])
    check_curved(checks, f"{name}.vtu", mesh, e, name)
    if "MinDihedral" in mesh.cell_data:
        angles = np.concatenate([np.asarray(mesh.cell_data["MinDihedral"][i]) for i, _ in cells_of(mesh, e.tetra)])
        checks.true(f"{name}.vtu MinDihedral in (0, 70.53] degrees",
                    len(angles) == e.tets and angles.min() > 0 and angles.max() < 70.6)
    else:
        checks.true(f"{name}.vtu has cell data MinDihedral", False)

    faces = read(os.path.join(folder, f"{name}.faces.vtu"))
    checks.equal(f"{name}.faces.vtu points (the mesh's)", len(faces.points), e.points)
    checks.equal(f"{name}.faces.vtu triangles", count_cells(faces, e.triangle), e.faces)
    checks.equal(f"{name}.faces.vtu LabelPair per triangle", value_counts(faces, "LabelPair", e.triangle),
                 dict(e.pairs))
    if e.order == 2:
        # The faces file shares the mesh's points: its triangle6 against the mesh's tetra10.
        tets = np.concatenate([data for _, data in cells_of(mesh, "tetra10")])
        wrong = tet10.face_edge_mismatches(tets, np.concatenate([data for _, data in cells_of(faces, "triangle6")]))
        checks.equal(f"{name}.faces.vtu: triangle6 mid-edge nodes that are not their edge's node in the tets", wrong, 0)


def check_vtk_legacy(checks, folder, name, e):
    mesh = read(os.path.join(folder, f"{name}.vtk"))
    checks.equal(f"{name}.vtk points", len(mesh.points), e.points)
    checks.equal(f"{name}.vtk tets", count_cells(mesh, e.tetra), e.tets)
    checks.equal(f"{name}.vtk Label per tet", value_counts(mesh, "Label", e.tetra), e.tets_per_label)
    check_curved(checks, f"{name}.vtk", mesh, e, name)


def check_msh(checks, folder, file, e):
    mesh = read(os.path.join(folder, file))
    checks.equal(f"{file} points", len(mesh.points), e.points)
    checks.equal(f"{file} tets", count_cells(mesh, e.tetra), e.tets)
    checks.equal(f"{file} gmsh:physical per tet", value_counts(mesh, "gmsh:physical", e.tetra), e.tets_per_label)
    checks.equal(f"{file} triangles", count_cells(mesh, e.triangle), e.faces)
    check_curved(checks, file, mesh, e, file.split("_")[0].split(".")[0])
    # Physical names: a volume group per label (tag = label), a surface group per label pair.
    names = {key: [int(x) for x in value] for key, value in mesh.field_data.items()}
    for label in e.tets_per_label:
        checks.equal(f"{file} physical group of label {label}", names.get(e.label_name(label)), [label, 3])
    triangles = value_counts(mesh, "gmsh:physical", e.triangle)
    for pair, count in e.pairs:
        group = names.get(e.pair_name(pair))
        checks.true(f"{file} has a surface physical group named {e.pair_name(pair)}",
                    group is not None and group[1] == 2)
        if group is not None:
            checks.equal(f"{file} triangles in group {e.pair_name(pair)}", triangles.get(group[0], 0), count)


def medit_keyword_refused(path):
    """Whether meshio's Medit reader stops at the all-letters test of a keyword (medit/_medit.py lines 201-202): in
    a file volmesh writes, only the P2 sections' keywords have a digit."""
    try:
        meshio.medit.read(path)
    except meshio.ReadError as error:
        # Raised on the line after the test (an empty ReadError).
        frame = traceback.extract_tb(error.__traceback__)[-1]
        return frame.name == "read_ascii_buffer" and "isalpha" in linecache.getline(frame.filename, frame.lineno - 1)
    return False


def check_medit(checks, folder, name, e, notes):
    file = f"{name}.mesh"
    path = os.path.join(folder, file)
    # The one allowed exception (see the docstring): order 2, meshio stopping at the P2 keyword and nowhere else.
    if e.order == 2 and medit_keyword_refused(path):
        notes.append(f"{file}: meshio {meshio.__version__} reads no TrianglesP2/TetrahedraP2 (the allowed exception); "
                     "check_gmsh reads it")
        return
    mesh = read(path)
    checks.equal(f"{file} points", len(mesh.points), e.points)
    checks.equal(f"{file} tets", count_cells(mesh, e.tetra), e.tets)
    checks.equal(f"{file} medit:ref per tet", value_counts(mesh, "medit:ref", e.tetra), e.tets_per_label)
    # Triangle ref = 1-based index of the face's label pair.
    checks.equal(f"{file} medit:ref per triangle", value_counts(mesh, "medit:ref", e.triangle),
                 {i + 1: count for i, (_, count) in enumerate(e.pairs)})
    check_curved(checks, file, mesh, e, name)


def check_abaqus(checks, folder, name, e):
    mesh = read(os.path.join(folder, f"{name}.inp"))
    checks.equal(f"{name}.inp points", len(mesh.points), e.points)
    checks.equal(f"{name}.inp tets", count_cells(mesh, e.tetra), e.tets)
    check_curved(checks, f"{name}.inp", mesh, e, name)
    sets = {key: sum(len(ids) for ids in blocks) for key, blocks in mesh.cell_sets.items()}
    checks.equal(f"{name}.inp element sets", sets, {e.label_name(label): n for label, n in e.tets_per_label.items()})


def check_stl(checks, folder, name, e):
    mesh = read(os.path.join(folder, f"{name}.stl"))
    # meshio merges the corners of STL's triangles by position: the vertices of the faces come back.
    checks.equal(f"{name}.stl points", len(mesh.points), e.face_vertices)
    checks.equal(f"{name}.stl triangles", count_cells(mesh, "triangle"), e.faces)


def check_ply(checks, folder, name, e):
    file = f"{name}.ply"
    mesh = read(os.path.join(folder, file))
    checks.equal(f"{file} points (the faces' vertices)", len(mesh.points), e.face_vertices)
    checks.equal(f"{file} triangles", count_cells(mesh, "triangle"), e.faces)
    inside = value_counts(mesh, "inside_label", "triangle")
    outside = value_counts(mesh, "outside_label", "triangle")
    checks.equal(f"{file} inside_label per triangle", inside, dict(collections.Counter(
        {label: sum(n for pair, n in e.pairs if pair[0] == label) for label in {p[0] for p, _ in e.pairs}})))
    checks.equal(f"{file} outside_label per triangle", outside, dict(collections.Counter(
        {label: sum(n for pair, n in e.pairs if pair[1] == label) for label in {p[1] for p, _ in e.pairs}})))


def check_tissue(checks, folder, name, label, tissue, extension):
    """One tissue's closed surface: its points and triangles, and the PLY's triangles per label across them."""
    file = f"{name}_tissue_{label}{extension}"
    mesh = read(os.path.join(folder, file))
    checks.equal(f"{file} points", len(mesh.points), tissue["points"])
    checks.equal(f"{file} triangles", count_cells(mesh, "triangle"), tissue["triangles"])
    checks.equal(f"{file} cell types", sorted({block.type for block in mesh.cells}), ["triangle"])
    if extension == ".ply":
        checks.equal(f"{file} neighbour per triangle", value_counts(mesh, "neighbour", "triangle"),
                     {int(k): v for k, v in tissue["neighbours"].items()})


def check_not_read(checks, folder, name):
    """What meshio 5.0 does not read (the docstring's list), still so."""
    for extension in (".feb", ".vtp"):
        checks.true(f"meshio {meshio.__version__} has no {extension} reader (it has one now: check those files too)",
                    extension not in meshio.extension_to_filetypes)
    try:
        read(os.path.join(folder, f"{name}_slicer.vtu"))
        checks.true(f"{name}_slicer.vtu: meshio {meshio.__version__} reads it now (its string array SPACE): "
                    "check it too, and say so in the docstring, README.md and mesh_io.hpp", False)
    except Exception:  # noqa: BLE001 - an AssertionError from the appended-data parser, as meshio 5.0 fails
        checks.passed += 1


def main():
    if len(sys.argv) != 2:
        sys.exit(f"usage: {NAME}.py FOLDER")
    folder = sys.argv[1]
    with open(os.path.join(folder, "expected.json")) as f:
        expected = json.load(f)
    checks = Checks()
    notes = []
    for name in ("box", "ball", "box2", "ball2"):
        e = Expected(expected[name])
        steps = [
            (f"{name}.vtu", lambda: check_vtu(checks, folder, name, e)),
            (f"{name}.vtk", lambda: check_vtk_legacy(checks, folder, name, e)),
            (f"{name}.msh", lambda: check_msh(checks, folder, f"{name}.msh", e)),
            (f"{name}_binary.msh", lambda: check_msh(checks, folder, f"{name}_binary.msh", e)),
            (f"{name}_22.msh", lambda: check_msh(checks, folder, f"{name}_22.msh", e)),
            (f"{name}.mesh", lambda: check_medit(checks, folder, name, e, notes)),
            (f"{name}.inp", lambda: check_abaqus(checks, folder, name, e)),
            (f"{name}.stl", lambda: check_stl(checks, folder, name, e)),
            (f"{name}.ply", lambda: check_ply(checks, folder, name, e)),
            (f"{name}_slicer.vtu", lambda: check_not_read(checks, folder, name)),
        ]
        steps += [(f"{name}_tissue_{label}{extension}",
                   lambda label=label, tissue=tissue, extension=extension: check_tissue(checks, folder, name, label, tissue, extension))
                  for label, tissue in e.tissues.items() for extension in (".stl", ".ply", ".obj")]
        for file, step in steps:
            try:
                step()
            except Exception as error:  # a reader failing on our file is a finding, not a crash of the check
                checks.failed.append(f"{file}: meshio could not read it: {type(error).__name__}: {error}")
    for note in notes:
        print(f"{NAME}: note: {note}")
    return checks.summary(NAME)


if __name__ == "__main__":
    sys.exit(main())
