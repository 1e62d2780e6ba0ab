#!/usr/bin/env python3
"""Opens the exported test meshes with meshio and checks that it finds what expected.json says.

Usage: python3 check_meshio.py FOLDER   (FOLDER written by write_test_meshes)

For every format meshio reads: the point and tet counts, the tets per label from the format's label data
("Label" in .vtu, "gmsh:physical" in .msh, "medit:ref" in .mesh, the element sets in .inp), and the
triangles per label pair where the format keeps them. Where this meshio cannot read a variant at all, the
script says why; a file meshio should read and does not is a failure.
"""
import collections
import contextlib
import io
import json
import os
import struct
import sys
import tempfile
import warnings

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
    """meshio.read without the blank lines some of its readers print."""
    with contextlib.redirect_stdout(io.StringIO()):
        return meshio.read(path)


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
        self.points = entry["points"]
        self.tets = entry["tets"]
        self.faces = entry["faces"]
        self.tets_per_label = {int(k): v for k, v in entry["tets_per_label"].items()}
        self.names = {int(k): v for k, v in entry["label_names"].items()}
        # Increasing (inside, outside), the order of face_label_pairs() in volmesh.
        self.pairs = sorted((tuple(int(x) for x in k.split("_")), v) for k, v in entry["face_pairs"].items())

    def label_name(self, label):
        return "outside" if label == 0 else self.names.get(label, f"label_{label}")

    def pair_name(self, pair):
        return f"{self.label_name(pair[0])}_{self.label_name(pair[1])}"


def read_vtu(path, notes):
    """meshio.read, or, for the one variant this meshio cannot read, a copy it can: VTK writes the "SPACE"
    field as a String <Array>, which meshio 5 neither finds among the appended blocks (it looks only for
    <DataArray>) nor has a type for. The copy declares it as a UInt8 <DataArray> over the same bytes, so the
    rest of the file is read unchanged and SPACE can still be checked."""
    try:
        return read(path)
    except Exception as error:  # meshio raises AssertionError, ReadError, KeyError... for this variant
        with open(path, "rb") as f:
            data = f.read()
        split = data.find(b"<AppendedData")
        header, rest = (data, b"") if split < 0 else (data[:split], data[split:])
        if b'<Array type="String"' not in header:
            raise
        notes.append(f"{os.path.basename(path)}: meshio {meshio.__version__} cannot read VTK String field data "
                     f"({type(error).__name__}{': ' if str(error) else ''}{error}); "
                     "read a copy declaring it as UInt8 bytes")
        header = header.replace(b'<Array type="String"', b'<DataArray type="UInt8"')
        header = header.replace(b"</Array>", b"</DataArray>")
        with tempfile.TemporaryDirectory() as folder:
            copy = os.path.join(folder, os.path.basename(path))
            with open(copy, "wb") as f:
                f.write(header + rest)
            return read(copy)


def field_string(value):
    array = np.asarray(value).ravel()
    if array.dtype.kind in "SU":
        return "".join(str(x) for x in array)
    return bytes(array.astype(np.uint8).tolist()).rstrip(b"\0").decode()


def check_vtu(checks, folder, name, e, notes):
    path = os.path.join(folder, f"{name}.vtu")
    mesh = read_vtu(path, notes)
    checks.equal(f"{name}.vtu points", len(mesh.points), e.points)
    checks.equal(f"{name}.vtu tets", count_cells(mesh, "tetra"), e.tets)
    checks.equal(f"{name}.vtu Label per tet", value_counts(mesh, "Label", "tetra"), e.tets_per_label)
    if "MinDihedral" in mesh.cell_data:
        angles = np.concatenate([np.asarray(mesh.cell_data["MinDihedral"][i]) for i, _ in cells_of(mesh, "tetra")])
        checks.true(f"{name}.vtu MinDihedral in (0, 70.53] degrees",
                    len(angles) == e.tets and angles.min() > 0 and angles.max() < 70.6)
    else:
        checks.true(f"{name}.vtu has cell data MinDihedral", False)
    space = mesh.field_data.get("SPACE")
    checks.equal(f"{name}.vtu field data SPACE", None if space is None else field_string(space), "LPS")

    faces = read_vtu(os.path.join(folder, f"{name}.faces.vtu"), notes)
    checks.equal(f"{name}.faces.vtu triangles", count_cells(faces, "triangle"), e.faces)
    checks.equal(f"{name}.faces.vtu LabelPair per triangle", value_counts(faces, "LabelPair", "triangle"),
                 dict(e.pairs))


def check_msh(checks, folder, file, e):
    mesh = read(os.path.join(folder, file))
    checks.equal(f"{file} points", len(mesh.points), e.points)
    checks.equal(f"{file} tets", count_cells(mesh, "tetra"), e.tets)
    checks.equal(f"{file} gmsh:physical per tet", value_counts(mesh, "gmsh:physical", "tetra"), e.tets_per_label)
    checks.equal(f"{file} triangles", count_cells(mesh, "triangle"), e.faces)
    # Physical names: a volume group per label (tag = label), a surface group per label pair.
    names = {key: [int(x) for x in value] for key, value in mesh.field_data.items()}
    for label in e.tets_per_label:
        checks.equal(f"{file} physical group of label {label}", names.get(e.label_name(label)), [label, 3])
    triangles = value_counts(mesh, "gmsh:physical", "triangle")
    for pair, count in e.pairs:
        group = names.get(e.pair_name(pair))
        checks.true(f"{file} has a surface physical group named {e.pair_name(pair)}",
                    group is not None and group[1] == 2)
        if group is not None:
            checks.equal(f"{file} triangles in group {e.pair_name(pair)}", triangles.get(group[0], 0), count)


def check_medit(checks, folder, name, e):
    mesh = read(os.path.join(folder, f"{name}.mesh"))
    checks.equal(f"{name}.mesh points", len(mesh.points), e.points)
    checks.equal(f"{name}.mesh tets", count_cells(mesh, "tetra"), e.tets)
    checks.equal(f"{name}.mesh medit:ref per tet", value_counts(mesh, "medit:ref", "tetra"), e.tets_per_label)
    # Triangle ref = 1-based index of the face's label pair.
    checks.equal(f"{name}.mesh medit:ref per triangle", value_counts(mesh, "medit:ref", "triangle"),
                 {i + 1: count for i, (_, count) in enumerate(e.pairs)})


def check_abaqus(checks, folder, name, e):
    mesh = read(os.path.join(folder, f"{name}.inp"))
    checks.equal(f"{name}.inp points", len(mesh.points), e.points)
    checks.equal(f"{name}.inp tets", count_cells(mesh, "tetra"), e.tets)
    sets = {key: sum(len(ids) for ids in blocks) for key, blocks in mesh.cell_sets.items()}
    checks.equal(f"{name}.inp element sets", sets, {e.label_name(label): n for label, n in e.tets_per_label.items()})


def check_stl(checks, folder, name, e):
    mesh = read(os.path.join(folder, f"{name}.stl"))
    checks.equal(f"{name}.stl triangles", count_cells(mesh, "triangle"), e.faces)


def meshio_reads_ply_face_properties():
    """Whether this meshio reads a binary PLY whose faces carry properties besides vertex_indices (meshio 5
    reads an element's properties one after the other for all elements, where PLY stores them per element)."""
    header = ("ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty double x\nproperty double y\n"
              "property double z\nelement face 2\nproperty list uchar int vertex_indices\nproperty int inside_label\n"
              "property int outside_label\nend_header\n")
    body = struct.pack("<9d", 0, 0, 0, 1, 0, 0, 0, 1, 0)
    body += struct.pack("<B3i2i", 3, 0, 1, 2, 5, 0) + struct.pack("<B3i2i", 3, 0, 2, 1, 5, 9)
    with tempfile.TemporaryDirectory() as folder:
        path = os.path.join(folder, "probe.ply")
        with open(path, "wb") as f:
            f.write(header.encode() + body)
        try:
            mesh = read(path)
            return (count_cells(mesh, "triangle") == 2 and
                    np.asarray(mesh.cell_data["outside_label"][0]).tolist() == [0, 9])
        except Exception:
            return False


def check_ply(checks, folder, name, e, notes, ply_readable):
    file = f"{name}.ply"
    if not ply_readable:
        notes.append(f"{file}: skipped, meshio {meshio.__version__} cannot read binary PLY faces with properties "
                     "besides vertex_indices (checked on a two-triangle probe)")
        return
    mesh = read(os.path.join(folder, file))
    checks.equal(f"{file} triangles", count_cells(mesh, "triangle"), e.faces)
    inside = value_counts(mesh, "inside_label", "triangle")
    outside = value_counts(mesh, "outside_label", "triangle")
    checks.equal(f"{file} inside_label per triangle", inside, dict(collections.Counter(
        {label: sum(n for pair, n in e.pairs if pair[0] == label) for label in {p[0] for p, _ in e.pairs}})))
    checks.equal(f"{file} outside_label per triangle", outside, dict(collections.Counter(
        {label: sum(n for pair, n in e.pairs if pair[1] == label) for label in {p[1] for p, _ in e.pairs}})))


def main():
    if len(sys.argv) != 2:
        sys.exit(f"usage: {NAME}.py FOLDER")
    folder = sys.argv[1]
    with open(os.path.join(folder, "expected.json")) as f:
        expected = json.load(f)
    checks = Checks()
    notes = []
    ply_readable = meshio_reads_ply_face_properties()
    for name in ("box", "ball"):
        e = Expected(expected[name])
        steps = [
            (f"{name}.vtu", lambda: check_vtu(checks, folder, name, e, notes)),
            (f"{name}.msh", lambda: check_msh(checks, folder, f"{name}.msh", e)),
            (f"{name}_binary.msh", lambda: check_msh(checks, folder, f"{name}_binary.msh", e)),
            (f"{name}_22.msh", lambda: check_msh(checks, folder, f"{name}_22.msh", e)),
            (f"{name}.mesh", lambda: check_medit(checks, folder, name, e)),
            (f"{name}.inp", lambda: check_abaqus(checks, folder, name, e)),
            (f"{name}.stl", lambda: check_stl(checks, folder, name, e)),
            (f"{name}.ply", lambda: check_ply(checks, folder, name, e, notes, ply_readable)),
        ]
        for file, step in steps:
            try:
                step()
            except Exception as error:  # a reader failing on our file is a finding, not a crash of the check
                checks.failed.append(f"{file}: meshio could not read it: {type(error).__name__}: {error}")
    for note in notes:
        print(f"{NAME}: note: {note}")
    for failure in checks.failed:
        print(f"{NAME}: FAILED: {failure}")
    if checks.failed:
        print(f"{NAME}: {checks.passed} checks passed, {len(checks.failed)} failed")
        return 1
    print(f"{NAME}: {checks.passed} checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
