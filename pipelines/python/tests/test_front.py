"""The Python front end: errors, progress, cancelling, nibabel and SimpleITK images."""
import math
import os
import signal
import sys
import threading
import types

import numpy as np
import pytest

import volmesh

from test_mesh import balls, tet_volumes


def cube(n=20):
    labels = np.zeros((n, n, n), np.uint8, order="F")
    labels[5:15, 5:15, 5:15] = 1
    return labels


@pytest.mark.parametrize("array,fragment", [
    (np.zeros((10, 10), np.uint8), "expected a 3-D image"),
    (np.zeros((4, 4, 4, 2), np.uint8), "expected a 3-D image"),
    (np.zeros((0, 4, 4), np.uint8), "every axis needs a voxel"),
    (np.zeros((8, 8, 8), np.complex64), "cannot be meshed"),
    (np.zeros((8, 8, 8), object), "cannot be meshed"),
    (np.full((8, 8, 8), 2**40, np.int64), "beyond int32"),
])
def test_bad_arrays_raise_value_error(array, fragment):
    with pytest.raises(ValueError, match=fragment):
        volmesh.mesh(array)


def test_non_finite_voxels_are_named():
    grey = np.zeros((8, 8, 8), np.float32, order="F")
    grey[3, 4, 5] = np.nan
    with pytest.raises(ValueError, match=r"1 non-finite values .* first at \[3, 4, 5\]"):
        volmesh.mesh(grey, iso=0.5)
    grey[3, 4, 5] = np.inf
    with pytest.raises(ValueError, match="non-finite"):
        volmesh.mesh(grey, iso=0.5)


@pytest.mark.parametrize("geometry,fragment", [
    (dict(spacing=(1, 0, 1)), "axis j must be a positive"),
    (dict(spacing=(1, -2, 1)), "axis j must be a positive"),
    (dict(spacing=(1, float("nan"), 1)), "axis j must be a positive"),
    (dict(spacing=(1, 1)), "spacing must be 3 numbers"),
    (dict(origin=(0, float("inf"), 0)), "must be finite"),
    (dict(direction=np.eye(2)), "3x3"),
    (dict(direction=[[1, 0, 0], [1, 1, 0], [0, 0, 1]]), "direction"),
])
def test_bad_geometry_raises_value_error(geometry, fragment):
    with pytest.raises(ValueError, match=fragment):
        volmesh.mesh(cube(), **geometry)


@pytest.mark.parametrize("keywords,parameter,fragment", [
    (dict(facet_size=-1), "facet_size", "facet_size -1 must be a positive number of mm"),
    (dict(cell_size=0), "cell_size", "must be a positive"),
    (dict(radius_edge=0.5), "radius_edge", "below 1"),
    (dict(preset="huge"), "preset", "expected coarse, default or fine"),
    (dict(sparse="maybe"), "sparse", "expected auto, on, off or stream"),
    (dict(sparse="stream"), "sparse", "stream reads a file slab by slab; the image in memory .* is whole already"),
    (dict(order=3), "order", "expected 1"),
    (dict(inside="left"), "inside", "expected 'above' or 'below'"),
    (dict(labels=[0]), "labels", "1..65535"),
    (dict(label_size={7: 1.0}), "label_size", "label 7 is not in the image"),
    (dict(tissues={1: "line\nbreak"}), "tissues", "is not a name"),
    (dict(tissues={1: ""}), "tissues", "is not a name"),
    (dict(facet_angle="wide"), "facet_angle", "must be a number"),
    (dict(pump="yes"), "pump", "True or False"),
    (dict(max_vertices=1.5), "max_vertices", "must be an integer"),
    (dict(threads=-1), "threads", "must be >= 0"),
    (dict(min_component_voxels=5, iso=0.5), "min_component_voxels", "applies to label maps"),
])
def test_bad_options_raise_invalid_argument_naming_the_keyword(keywords, parameter, fragment):
    with pytest.raises(volmesh.InvalidArgumentError, match=fragment) as error:
        volmesh.mesh(cube(), **keywords)
    assert isinstance(error.value, ValueError) and isinstance(error.value, volmesh.Error)
    assert error.value.parameter == parameter and error.value.exit_status == 64 and error.value.code == "invalid-argument"
    assert "\n" not in str(error.value)


def test_unknown_keyword_and_progress_not_callable_are_type_errors():
    with pytest.raises(TypeError):
        volmesh.mesh(cube(), facet_sise=2)  # noqa: the typo is the test
    with pytest.raises(TypeError, match="unknown keyword 'facet_sise'"):
        volmesh.mesh_file("x.nrrd", facet_sise=2)
    with pytest.raises(TypeError, match="progress must be callable"):
        volmesh.mesh(cube(), progress=3)


def test_file_errors_carry_the_commands_exit_status(tmp_path):
    with pytest.raises(volmesh.NoInputError) as error:
        volmesh.mesh_file(tmp_path / "missing.nrrd")
    assert error.value.exit_status == 66 and "missing.nrrd" in str(error.value)
    damaged = tmp_path / "damaged.nrrd"
    damaged.write_bytes(b"NRRD0004\ntype: float\ndimension: 3\nsizes: 10 10 10\nencoding: raw\n\n" + b"\0" * 40)
    with pytest.raises(volmesh.BadDataError) as error:
        volmesh.mesh_file(damaged, iso=1)
    assert error.value.exit_status == 65 and "damaged.nrrd" in str(error.value)
    with pytest.raises(volmesh.BadDataError):
        volmesh.read_image(damaged)
    with pytest.raises(volmesh.NoInputError, match="none.txt"):
        volmesh.mesh(cube(), tissues=tmp_path / "none.txt")


def test_progress_stages_in_order_fractions_never_decreasing():
    calls = []
    volmesh.mesh(balls(), spacing=(1.0, 1.1, 0.9), progress=lambda stage, fraction: calls.append((stage, fraction)))
    stages = [s for k, (s, _) in enumerate(calls) if k == 0 or calls[k - 1][0] != s]
    assert stages[:3] == ["read", "oracle", "refine"] and "pump" in stages and stages[-1] == "check", stages
    assert len(stages) == len(set(stages)), "each stage once"
    for stage in stages:
        fractions = [f for s, f in calls if s == stage]
        assert all(0 <= f <= 1 for f in fractions) and fractions == sorted(fractions), (stage, fractions)


def big_case():
    """A case that takes seconds: fine sizes on nested balls."""
    return dict(array=balls((60, 60, 60), (1, 1, 1), (12, 25)), facet_size=1.0, cell_size=1.0)


def test_an_exception_in_progress_stops_the_run_and_is_raised():
    class Stop(Exception):
        pass

    seen = []

    def progress(stage, fraction):
        seen.append(stage)
        if stage == "refine" and fraction > 0:
            raise Stop("enough")

    case = big_case()
    with pytest.raises(Stop, match="enough"):
        volmesh.mesh(case.pop("array"), progress=progress, **case)
    assert "pump" not in seen, "stopped in the refinement"


def test_ctrl_c_cancels_the_run_with_keyboard_interrupt(tmp_path):
    """SIGINT while the GIL is released: the run stops in its stage and KeyboardInterrupt is raised."""
    seen = []
    timer = None

    def progress(stage, fraction):
        nonlocal timer
        seen.append(stage)
        if stage == "refine" and timer is None:
            timer = threading.Timer(0.2, os.kill, (os.getpid(), signal.SIGINT))
            timer.start()

    case = big_case()
    with pytest.raises(KeyboardInterrupt):
        volmesh.mesh(case.pop("array"), progress=progress, **case)
    timer.join()
    assert "check" not in seen, f"cancelled before the end (stages seen: {sorted(set(seen))})"
    # The interpreter is fine afterwards, and so is the next run.
    assert len(volmesh.mesh(cube()).tets) > 0


def test_the_gil_is_released_while_meshing():
    ticks = []
    stop = threading.Event()

    def tick():
        while not stop.is_set():
            ticks.append(1)
            stop.wait(0.01)

    thread = threading.Thread(target=tick)
    case = big_case()
    case["facet_size"], case["cell_size"] = 1.5, 1.5
    counted = []
    thread.start()
    try:
        volmesh.mesh(case.pop("array"), progress=lambda s, f: counted.append(len(ticks)) if s == "pump" and not counted else None, **case)
    finally:
        stop.set()
        thread.join()
    assert counted and counted[0] > 3, "another Python thread ran during the refinement"


def oblique_affine():
    """RAS affine of an oblique, anisotropic, offset image: rotation about a tilted axis times the spacing."""
    axis = np.array([1.0, -2.0, 0.5]) / np.linalg.norm([1.0, -2.0, 0.5])
    angle = 0.6
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    rotation = np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * k @ k
    affine = np.eye(4)
    affine[:3, :3] = rotation @ np.diag([0.9, 1.2, 1.5])
    affine[:3, 3] = [-40.0, 12.5, 30.0]
    return affine


def test_nibabel_round_trip_with_an_oblique_affine(tmp_path):
    nib = pytest.importorskip("nibabel")
    labels = np.zeros((30, 26, 22), np.int16)
    labels[6:20, 5:18, 4:15] = 3
    affine = oblique_affine()
    path = tmp_path / "seg.nii.gz"
    nib.save(nib.Nifti1Image(labels, affine), path)
    img = nib.load(path)
    array, geometry = volmesh.from_nibabel(img)
    assert array.dtype == np.int16, "the stored type, not get_fdata's float64"
    mesh = volmesh.mesh(array, **geometry)
    # Back through nibabel's affine: LPS -> RAS, then voxel indices. The mesh's label-3 box is the voxels'
    # box (within half a voxel beyond the last voxel centres, where the label's boundary lies).
    ras = mesh.points * [-1, -1, 1]
    ijk = (np.linalg.inv(affine) @ np.c_[ras, np.ones(len(ras))].T).T[:, :3]
    box = ijk[np.unique(mesh.tets[mesh.tet_labels == 3])]
    np.testing.assert_allclose(box.min(axis=0), [5.5, 4.5, 3.5], atol=0.1)
    np.testing.assert_allclose(box.max(axis=0), [19.5, 17.5, 14.5], atol=0.1)
    volume = tet_volumes(mesh.points, mesh.tets).sum()
    assert abs(volume - labels.astype(bool).sum() * 0.9 * 1.2 * 1.5) < 0.03 * volume
    # volmesh's own NIfTI reader (ITK) agrees with nibabel about where the voxels are.
    _, read_geometry = volmesh.read_image(path)
    np.testing.assert_allclose(read_geometry["origin"], geometry["origin"], atol=1e-4)
    np.testing.assert_allclose(read_geometry["spacing"], geometry["spacing"], atol=1e-5)
    np.testing.assert_allclose(read_geometry["direction"], geometry["direction"], atol=1e-5)


def test_from_nibabel_refuses_shear():
    img = types.SimpleNamespace(dataobj=cube(), affine=np.array([[1, 0.5, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]]))
    with pytest.raises(ValueError, match="shear"):
        volmesh.from_nibabel(img)


def test_from_sitk_transposes_the_view_without_copying(monkeypatch):
    """A stand-in for SimpleITK (not in Debian): its array view is [k, j, i], its geometry LPS."""
    labels = cube(20)
    view_kji = np.ascontiguousarray(labels.transpose(2, 1, 0))
    fake = types.ModuleType("SimpleITK")
    fake.GetArrayViewFromImage = lambda img: img.view
    monkeypatch.setitem(sys.modules, "SimpleITK", fake)

    class Image:
        view = view_kji

        def GetDimension(self):
            return 3

        def GetNumberOfComponentsPerPixel(self):
            return 1

        def GetSpacing(self):
            return (0.5, 0.6, 0.7)

        def GetOrigin(self):
            return (1.0, 2.0, 3.0)

        def GetDirection(self):
            return (0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0)

    array, geometry = volmesh.from_sitk(Image())
    assert array.flags.f_contiguous and np.shares_memory(array, view_kji)
    np.testing.assert_array_equal(array, labels)
    assert geometry["direction"] == [(0.0, -1.0, 0.0), (1.0, 0.0, 0.0), (0.0, 0.0, 1.0)]
    mesh = volmesh.mesh(array, **geometry)
    # Voxel (i, j, k) is at origin + direction @ (spacing * ijk): the cube's first voxel centre (5, 5, 5).
    lo = np.array([1.0, 2.0, 3.0]) + np.array(geometry["direction"]) @ (np.array([0.5, 0.6, 0.7]) * 4.5)
    hi = np.array([1.0, 2.0, 3.0]) + np.array(geometry["direction"]) @ (np.array([0.5, 0.6, 0.7]) * 14.5)
    np.testing.assert_allclose(mesh.points.min(axis=0), np.minimum(lo, hi), atol=0.05)
    np.testing.assert_allclose(mesh.points.max(axis=0), np.maximum(lo, hi), atol=0.05)


def test_calls_from_two_threads_at_once_give_the_sequential_meshes():
    """Each call has its own oracle, complex and reporter: concurrent calls neither mix nor change results."""
    arrays = [balls(), balls(radii_mm=(4.0, 8.0))]
    sequential = [volmesh.mesh(a, spacing=(1.0, 1.1, 0.9)) for a in arrays]
    concurrent = [None, None]

    def run(k):
        concurrent[k] = volmesh.mesh(arrays[k], spacing=(1.0, 1.1, 0.9))

    threads = [threading.Thread(target=run, args=(k,)) for k in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for one, other in zip(sequential, concurrent):
        np.testing.assert_array_equal(one.points, other.points)
        np.testing.assert_array_equal(one.tets, other.tets)
