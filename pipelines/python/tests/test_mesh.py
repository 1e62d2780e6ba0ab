"""volmesh.mesh on numpy arrays: the mesh's properties, every keyword reaching the run, the outputs."""
import json
import math
import os
import subprocess
import tracemalloc

import numpy as np
import pytest

import volmesh


def balls(shape=(32, 30, 28), spacing=(1.0, 1.1, 0.9), radii_mm=(5.0, 9.0), order="F"):
    """Nested balls about the middle, label 1 inside, 2 around it; sizes in mm."""
    idx = np.indices(shape, dtype=np.float64)
    centre = [(n - 1) / 2 for n in shape]
    r = np.sqrt(sum(((idx[a] - centre[a]) * spacing[a]) ** 2 for a in range(3)))
    labels = np.zeros(shape, np.uint8)
    labels[r < radii_mm[1]] = 2
    labels[r < radii_mm[0]] = 1
    return np.asarray(labels, order=order)


def tet_volumes(points, tets):
    a, b, c, d = (points[tets[:, k]] for k in range(4))
    return np.einsum("ij,ij->i", np.cross(b - a, c - a), d - a) / 6


def test_nested_balls_mesh_is_valid_closed_and_has_the_voxels_volumes():
    labels = balls()
    spacing = (1.0, 1.1, 0.9)
    mesh = volmesh.mesh(labels, spacing=spacing, origin=(10, -20, 5))
    assert mesh.points.shape[1] == 3 and mesh.points.dtype == np.float64
    assert mesh.tets.shape[1] == 4 and mesh.tets.min() >= 0 and mesh.tets.max() < len(mesh.points)
    assert sorted(set(mesh.tet_labels.tolist())) == [1, 2]
    volumes = tet_volumes(mesh.points, mesh.tets)
    assert volumes.min() > 0, "every tet positively oriented"
    voxel_mm3 = math.prod(spacing)
    for label in (1, 2):
        mesh_mm3 = volumes[mesh.tet_labels == label].sum()
        image_mm3 = (labels == label).sum() * voxel_mm3
        assert abs(mesh_mm3 - image_mm3) < 0.03 * image_mm3, (label, mesh_mm3, image_mm3)
    # Faces: the outer sphere (2 | 0) and the interface (1 | 2), each closed: every edge in two triangles.
    pairs = {tuple(p) for p in mesh.face_labels.tolist()}
    assert pairs == {(2, 0), (1, 2)}, pairs
    for pair in pairs:
        faces = mesh.faces[(mesh.face_labels == pair).all(axis=1)]
        edges = np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1)
        _, counts = np.unique(edges, axis=0, return_counts=True)
        assert (counts == 2).all(), pair
        vertices = len(np.unique(faces))
        assert vertices - len(counts) + len(faces) == 2, "a sphere: Euler characteristic 2"
    # Points in the patient frame: the origin shifts them.
    centre = np.array([10 + 15.5 * 1.0, -20 + 14.5 * 1.1, 5 + 13.5 * 0.9])
    inner = mesh.points[np.unique(mesh.faces[(mesh.face_labels == (1, 2)).all(axis=1)])]
    assert abs(np.linalg.norm(inner - centre, axis=1).mean() - 5.0) < 0.6
    report = mesh.report
    assert report["tets"] == len(mesh.tets) and report["vertices"] == len(mesh.points)
    assert report["check"]["ok"] and mesh.check()["ok"]
    assert mesh.check()["labels"]["1"]["euler_characteristic"] == 2
    assert mesh.quality()["min_dihedral_deg"] > 5
    assert report["input"] == "array" and len(report["input_sha256"]) == 64
    assert report["input_geometry"]["origin_mm"] == [10, -20, 5]


def test_arrays_are_read_in_place_or_copied_once():
    """A Fortran-ordered array is not copied (numpy's allocations are traced); a C-ordered one is, once."""
    labels = balls((64, 64, 64), (1, 1, 1), (10, 20))
    for order, copied in (("F", False), ("C", True)):
        array = np.asarray(labels, order=order)
        tracemalloc.start()
        volmesh.mesh(array, facet_size=6, cell_size=8, facet_distance=2, pump=False)
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        assert (peak >= array.nbytes) == copied, (order, peak, array.nbytes)


def test_c_and_fortran_order_and_converted_dtypes_give_the_same_mesh():
    reference = volmesh.mesh(balls(order="F"), spacing=(1.0, 1.1, 0.9))
    for array in (balls(order="C"), balls().astype(np.int64), balls().astype(np.uint16)[::1, ::1, ::1]):
        other = volmesh.mesh(array, spacing=(1.0, 1.1, 0.9))
        np.testing.assert_array_equal(other.points, reference.points)
        np.testing.assert_array_equal(other.tets, reference.tets)
        np.testing.assert_array_equal(other.tet_labels, reference.tet_labels)
    # A bool mask is a one-label map.
    mask = volmesh.mesh(balls() == 1, spacing=(1.0, 1.1, 0.9))
    assert set(mask.tet_labels.tolist()) == {1}


def test_grey_level_above_and_below_the_isovalue():
    idx = np.indices((30, 30, 30), dtype=np.float32)
    distance = np.sqrt(((idx - 14.5) ** 2).sum(axis=0))
    grey = np.asfortranarray(100 - distance * 10)  # 100 at the centre, 0 at 10 mm
    above = volmesh.mesh(grey, iso=50.0)  # a ball of radius 5
    # Inscribed in the (convex) ball: its vertices are on the sphere, so its volume is below the ball's.
    ratio = tet_volumes(above.points, above.tets).sum() / (4 / 3 * math.pi * 125)
    assert 0.92 < ratio < 1.0, ratio
    assert above.report["parameters"]["kind"] == "grey" and above.report["parameters"]["iso"] == 50
    below = volmesh.mesh(grey, iso=50.0, inside="below", facet_size=3, cell_size=4)
    assert below.report["parameters"]["inside"] == "below"
    # Below 50 is the box minus the ball: a shell, Euler characteristic 4 of its two surfaces.
    assert below.check()["labels"]["1"]["euler_characteristic"] == 4


def test_order_two_gives_ten_node_tets_with_nodes_on_the_sphere(tmp_path, volmesh_command):
    mesh = volmesh.mesh(balls(radii_mm=(5.0, 9.0)) > 0, spacing=(1.0, 1.1, 0.9), smooth=0.6, order=2)
    assert mesh.order == 2 and mesh.tets.shape[1] == 10 and mesh.faces.shape[1] == 6
    assert mesh.report["order2"]["tets_not_valid"] == 0 and mesh.check()["ok"]
    edges = [(0, 1), (1, 2), (2, 0), (0, 3), (1, 3), (2, 3)]  # VTK's order
    tet = mesh.tets[0]
    for k, (a, b) in enumerate(edges):
        node = mesh.points[tet[4 + k]]
        middle = (mesh.points[tet[a]] + mesh.points[tet[b]]) / 2
        assert np.linalg.norm(node - middle) <= 0.5 * np.linalg.norm(mesh.points[tet[a]] - mesh.points[tet[b]])
    # meshio's tetra10 is VTK's node order, the same as Mesh's: written by meshio and read by volmesh's own
    # reader, the curved tets have the volume volmesh gave them (a node in a wrong slot changes it).
    meshio = pytest.importorskip("meshio")
    converted = mesh.to_meshio()
    assert [block.type for block in converted.cells] == ["tetra10", "triangle6"]
    meshio.write(tmp_path / "p2.vtu", meshio.Mesh(converted.points, [converted.cells[0]], cell_data={"Label": [mesh.tet_labels]}))
    stats = json.loads(subprocess.run([volmesh_command, "stats", str(tmp_path / "p2.vtu"), "--json"], check=True, capture_output=True).stdout)
    assert stats["order"] == 2 and stats["check"]["ok"]
    curved = mesh.report["order2"]["curved_volume_mm3"]
    assert abs(stats["check"]["labels"]["1"]["volume_mm3"] - curved) < 1e-9 * curved


# Each keyword, a value other than its default, and where the report shows it was used.
KEYWORDS = [
    ("labels", [2], lambda r: r["parameters"]["labels"] == [2] and list(r["check"]["labels"]) == ["2"]),
    ("tissues", {1: "core", 2: "shell"}, lambda r: r["tissues"] == {"1": "core", "2": "shell"}),
    ("smooth", 0.5, lambda r: r["parameters"]["smooth_sigma_mm"] == 0.5),
    ("min_component_voxels", 3, lambda r: r["parameters"]["min_component_voxels"] == 3),
    ("facet_angle", 25.0, lambda r: r["criteria"]["facet_angle_deg"] == 25),
    ("facet_size", 2.5, lambda r: r["criteria"]["facet_size_mm"] == 2.5),
    ("facet_distance", 0.8, lambda r: r["criteria"]["facet_distance_mm"] == 0.8),
    ("cell_size", 3.5, lambda r: r["criteria"]["cell_size_mm"] == 3.5),
    ("radius_edge", 2.5, lambda r: r["criteria"]["radius_edge"] == 2.5),
    ("min_size", 0.2, lambda r: r["criteria"]["min_size_mm"] == 0.2),
    ("junction_distance", 0.5, lambda r: r["criteria"]["junction_distance_mm"] == 0.5),
    ("boundary_sliver_angle", 0.0, lambda r: r["parameters"]["boundary_sliver_angle_deg"] == 0 and r["criteria"]["boundary_sliver_angle_deg"] is None),
    ("volume_tolerance", 0.0, lambda r: r["parameters"]["volume_tolerance"] == 0),
    ("label_size", {1: 1.5}, lambda r: r["parameters"]["label_size_mm"] == {"1": 1.5}),
    ("no_facet_distance", True, lambda r: r["criteria"]["facet_distance_mm"] is None),
    ("no_cell_size", True, lambda r: r["criteria"]["cell_size_mm"] is None),
    ("max_vertices", 300, lambda r: r["hit_max_vertices"] and r["vertices"] <= 400),
    ("manifold_fix", False, lambda r: r["parameters"]["manifold_fix"] is False and "manifold_fix" not in r),
    ("pump", False, lambda r: r["parameters"]["pump"] is False and "pump" not in r),
    ("perturb", False, lambda r: r["parameters"]["perturb"] is False and "perturb" not in r),
    ("pump_target_angle", 12.0, lambda r: r["parameters"]["pump_target_angle_deg"] == 12),
    ("pump_time_limit", 100.0, lambda r: r["parameters"]["pump_time_limit_s"] == 100),
    ("order", 2, lambda r: r["order2"]["edges"] > 0),
    ("preset", "coarse", lambda r: r["parameters"]["preset"] == "coarse"),
    ("sparse", "on", lambda r: r["oracle"] == "sparse (OpenVDB)"),
    ("threads", 1, lambda r: r["parameters"]["threads"] == 1),
]


@pytest.mark.parametrize("keyword,value,used", KEYWORDS, ids=[k[0] for k in KEYWORDS])
def test_every_keyword_reaches_the_run(keyword, value, used):
    mesh = volmesh.mesh(balls(), spacing=(1.0, 1.1, 0.9), **{keyword: value})
    assert used(mesh.report), mesh.report["parameters"]


def test_size_field_keywords(tmp_path):
    sizes = np.full((8, 8, 8), 2.0, np.float32, order="F")
    path = tmp_path / "sizes.nrrd"
    # An image file of sizes covering the array: a NRRD written by hand (raw float, LPS).
    header = ("NRRD0004\ntype: float\ndimension: 3\nspace: left-posterior-superior\nsizes: 8 8 8\n"
              "space directions: (5,0,0) (0,5.5,0) (0,0,4.5)\nkinds: domain domain domain\nendian: little\n"
              "encoding: raw\nspace origin: (-2,-2,-2)\n\n")
    path.write_bytes(header.encode() + sizes.tobytes(order="F"))
    for keyword, field in (("size_field", "size_field"), ("facet_size_field", "facet_size_field")):
        mesh = volmesh.mesh(balls(), spacing=(1.0, 1.1, 0.9), **{keyword: path})
        assert mesh.report["parameters"][field] == str(path)
    lifted = volmesh.mesh(balls(), spacing=(1.0, 1.1, 0.9), size_field=path, lipschitz=True)
    assert lifted.report["parameters"]["lipschitz"] is True


def test_direction_rotates_the_points():
    """The mesher works in the image's grid frame; the points come out rotated by the direction (rounding in
    the frames' conversions may change later choices, so the shapes are compared, not the points)."""
    angle = math.radians(30)
    rotation = np.array([[math.cos(angle), -math.sin(angle), 0], [math.sin(angle), math.cos(angle), 0], [0, 0, 1]])
    plain = volmesh.mesh(balls(), spacing=(1.0, 1.1, 0.9))
    turned = volmesh.mesh(balls(), spacing=(1.0, 1.1, 0.9), direction=rotation)
    back = turned.points @ rotation  # rotation^-1 applied to each row
    for label in (1, 2):
        for mesh, points in ((plain, plain.points), (turned, back)):
            volumes = tet_volumes(points, mesh.tets)
            assert volumes.min() > 0
        expected = tet_volumes(plain.points, plain.tets)[plain.tet_labels == label]
        found = tet_volumes(back, turned.tets)[turned.tet_labels == label]
        assert abs(found.sum() - expected.sum()) < 0.01 * expected.sum()
        centroid = lambda p, t, v: (p[t].mean(axis=1) * v[:, None]).sum(axis=0) / v.sum()  # noqa: E731
        np.testing.assert_allclose(centroid(back, turned.tets[turned.tet_labels == label], found),
                                   centroid(plain.points, plain.tets[plain.tet_labels == label], expected), atol=0.05)


def test_write_every_format_and_to_meshio(tmp_path):
    meshio = pytest.importorskip("meshio")
    mesh = volmesh.mesh(balls(), spacing=(1.0, 1.1, 0.9), tissues={1: "core", 2: "shell"})
    for name in ("m.vtu", "m.msh", "m.mesh", "m.inp", "m.feb", "m.stl", "m.ply", "surf/{name}.stl"):
        (tmp_path / "surf").mkdir(exist_ok=True)
        mesh.write(tmp_path / name)
    assert (tmp_path / "surf" / "core.stl").exists() and (tmp_path / "surf" / "shell.stl").exists()
    assert b"core" in (tmp_path / "m.msh").read_bytes() and b"ELSET=core" in (tmp_path / "m.inp").read_bytes().replace(b" ", b"")
    mesh.write(tmp_path / "m22.msh", format="msh22")
    assert (tmp_path / "m22.msh").read_bytes().startswith(b"$MeshFormat\n2.2")
    converted = mesh.to_meshio()
    assert len(converted.cells_dict["tetra"]) == len(mesh.tets)
    np.testing.assert_array_equal(converted.cell_data_dict["Label"]["tetra"], mesh.tet_labels)
    meshio.write(tmp_path / "via_meshio.vtu", converted)
    back = meshio.read(tmp_path / "via_meshio.vtu")
    assert len(back.cells_dict["tetra"]) == len(mesh.tets)


def test_write_refusals_leave_nothing(tmp_path):
    mesh = volmesh.mesh(balls(), spacing=(1.0, 1.1, 0.9))
    with pytest.raises(volmesh.CannotCreateOutputError) as error:
        mesh.write(tmp_path / "missing" / "m.vtu")
    assert error.value.exit_status == 73 and "missing" in str(error.value)
    with pytest.raises(volmesh.InvalidArgumentError) as error:
        mesh.write(tmp_path / "m.xyz")
    assert error.value.exit_status == 64 and "m.xyz" in str(error.value)
    with pytest.raises(volmesh.InvalidArgumentError) as error:
        mesh.write(tmp_path / "m.vtu", format="msh22")
    assert error.value.parameter == "format"
    assert os.listdir(tmp_path) == []


def test_same_mesh_as_the_command_line_bit_for_bit(tmp_path, volmesh_command, testdata):
    """The command, mesh_file and mesh(read_image) on the liver, the same options: the same .msh bytes."""
    liver = testdata / "liver.inr.gz"
    options = dict(facet_size=6, facet_distance=4, cell_size=8, labels=[127, 255])
    command = tmp_path / "command.msh"
    subprocess.run([volmesh_command, "mesh", str(liver), "--facet-size", "6", "--facet-distance", "4", "--cell-size", "8",
                    "--labels", "127,255", "-o", str(command), "--quiet"], check=True)
    volmesh.mesh_file(liver, **options).write(tmp_path / "file.msh")
    array, geometry = volmesh.read_image(liver)
    assert array.dtype == np.uint8 and array.flags.f_contiguous
    from_array = volmesh.mesh(array, **geometry, **options)
    from_array.write(tmp_path / "array.msh")
    assert (tmp_path / "file.msh").read_bytes() == command.read_bytes()
    assert (tmp_path / "array.msh").read_bytes() == command.read_bytes()
    report = json.loads((tmp_path / "command.report.json").read_text())
    assert from_array.report["input_geometry"] == report["input_geometry"]
    assert from_array.report["criteria"] == report["criteria"]


def test_defaults_are_the_command_lines(tmp_path, volmesh_command, testdata):
    skull = testdata / "skull_2.9.inr"
    subprocess.run([volmesh_command, "mesh", str(skull), "--iso", "2.9", "-o", str(tmp_path / "c.msh"), "--quiet"], check=True)
    report = json.loads((tmp_path / "c.report.json").read_text())
    mesh = volmesh.mesh_file(skull, iso=2.9)
    assert mesh.report["criteria"] == report["criteria"]
    assert mesh.report["tets"] == report["tets"]


def test_version_is_the_commands(volmesh_command):
    out = subprocess.run([volmesh_command, "--version"], check=True, capture_output=True, text=True).stdout
    assert out.strip() == f"volmesh {volmesh.__version__}"
