"""volmesh: tetrahedral meshes of medical images for finite-element simulation, from Python.

    import numpy as np, volmesh
    labels = np.zeros((40, 40, 40), np.uint8, order="F")
    labels[10:30, 10:30, 10:30] = 1
    mesh = volmesh.mesh(labels, spacing=(0.5, 0.5, 0.5))
    mesh.points, mesh.tets, mesh.tet_labels     # numpy arrays
    mesh.write("cube.msh"); mesh.report["quality"]

Arrays are indexed ``array[i, j, k]``: i, j, k are the image's index axes, i varying fastest in the file, as
nibabel's ``img.dataobj`` gives them (SimpleITK's ``GetArrayFromImage`` gives ``[k, j, i]``: use
``from_sitk``). Geometry is in millimetres in the patient's LPS frame, like every volmesh file: ``origin`` is
the centre of voxel (0, 0, 0), ``direction`` a 3x3 matrix whose column c is the world direction of index axis
c, ``spacing`` the distance between voxel centres along i, j, k. A Fortran-ordered array of a supported dtype
(uint8, int8, uint16, int16, uint32, int32, float32, float64) is read in place, never copied; other orders are
copied once, bool is read as uint8, and int64/uint64 arrays are copied to int32 when their values fit.

Integer arrays without ``iso`` are label maps (one tissue per non-zero label); with ``iso`` any array is a grey
level image meshed where it is above (``inside="above"``) or below the isovalue. The options, defaults and
checks are the ``volmesh mesh`` command's (one implementation underneath): ``None`` means the command's
default (derived from the spacing and the object's size where the command derives it).

Errors raise ``volmesh.Error`` subclasses, carrying ``code`` (``"bad-data"``...), ``exit_status`` (the
command's exit code for it), ``parameter`` (the keyword at fault, or None) and the one-line ``message``;
``InvalidArgumentError`` is also a ``ValueError``, like the ``ValueError`` a bad array raises. The GIL is
released while meshing; ``progress(stage, fraction)`` is called along the way (at most 20 times a second per
stage); Ctrl-C, or an exception raised by ``progress``, stops the run and is raised from the call.
"""

import inspect
import json
import logging
import math
import os

import numpy as np

from . import _volmesh

__version__ = _volmesh.__version__

__all__ = [
    "mesh", "mesh_file", "read_image", "read_segmentation", "from_nibabel", "from_sitk", "Mesh",
    "Error", "InvalidArgumentError", "BadDataError", "NoInputError", "InternalError", "CannotCreateOutputError",
    "TemporaryError", "CancelledError",
]

logging.getLogger("volmesh").addHandler(logging.NullHandler())


class Error(Exception):
    """A volmesh error: ``code``, ``exit_status`` (the command line's), ``parameter`` (or None), ``message``."""

    code = "internal"
    exit_status = 70
    parameter = None

    @property
    def message(self):
        return str(self)

    @message.setter
    def message(self, value):
        self.args = (value,)


class InvalidArgumentError(Error, ValueError):
    """An option's value is wrong (exit 64)."""

    code, exit_status = "invalid-argument", 64


class BadDataError(Error):
    """An input exists but its content is unusable (exit 65)."""

    code, exit_status = "bad-data", 65


class NoInputError(Error):
    """An input file or folder is missing or unreadable (exit 66)."""

    code, exit_status = "no-input", 66


class InternalError(Error):
    """A bug or an unexpected library failure (exit 70)."""

    code, exit_status = "internal", 70


class CannotCreateOutputError(Error):
    """An output cannot be written (exit 73)."""

    code, exit_status = "cannot-create-output", 73


class TemporaryError(Error):
    """Out of memory or another transient failure: retrying may work (exit 75)."""

    code, exit_status = "temporary", 75


class CancelledError(Error):
    """The run was asked to stop (exit 130)."""

    code, exit_status = "cancelled", 130


_volmesh._set_error_classes({
    "invalid-argument": InvalidArgumentError, "bad-data": BadDataError, "no-input": NoInputError,
    "internal": InternalError, "cannot-create-output": CannotCreateOutputError, "temporary": TemporaryError,
    "cancelled": CancelledError,
})


class Mesh:
    """A labeled tetrahedral mesh: numpy arrays in mm (LPS) and the run's report.

    ``points``      (N, 3) float64: the vertices, then (order 2) the mid-edge nodes
    ``tets``        (M, 4) or (M, 10) int64 indices into points; 10-node tets in VTK's (and meshio's) order:
                    vertices 0-3, then the nodes of edges 01, 12, 20, 03, 13, 23
    ``tet_labels``  (M,) int32: each tet's tissue label
    ``faces``       (K, 3) or (K, 6): the boundary and interface triangles, oriented outward from ``inside``
    ``face_labels`` (K, 2) int32: (inside, outside) labels of each triangle (0 outside every tissue)
    ``report``      the run's report, the dict the command's JSON report holds
    """

    def __init__(self, native):
        self._native = native
        self._cache = {}

    def _array(self, name):
        if name not in self._cache:
            array = getattr(self._native, name)
            array.flags.writeable = False  # the mesh's own data: change a copy
            self._cache[name] = array
        return self._cache[name]

    points = property(lambda self: self._array("points"))
    tets = property(lambda self: self._array("tets"))
    tet_labels = property(lambda self: self._array("tet_labels"))
    faces = property(lambda self: self._array("faces"))
    face_labels = property(lambda self: self._array("face_labels"))

    @property
    def order(self):
        """1 for 4-node tets, 2 for 10-node tets."""
        return self._native.order

    @property
    def report(self):
        if "report" not in self._cache:
            self._cache["report"] = json.loads(self._native.report_json())
        return self._cache["report"]

    @property
    def tissues(self):
        """The tissues' names by label (from ``tissues``), as the outputs name them."""
        return {int(label): name for label, name in self.report["tissues"].items()}

    def _figures(self):
        """check_mesh's and quality_report's figures, computed once: the mesh does not change."""
        if "figures" not in self._cache:
            self._cache["figures"] = json.loads(self._native.check_json())
        return self._cache["figures"]

    def check(self):
        """The mesh validated by check_mesh (once: the mesh does not change): ``{"ok": bool, "findings": [...],
        "labels": {label: topology, volume}}``."""
        return self._figures()["check"]

    def quality(self):
        """Dihedral angles, radius ratios and their histograms, as the report's ``quality``."""
        return self._figures()["quality"]

    def write(self, path, format=None, progress=None):
        """Writes the mesh to ``path`` in the format of its extension (.vtu .vtk .msh .mesh .inp .feb .stl .ply),
        or ``format`` (``volmesh mesh --format``'s names: msh22, msh41-binary, ...); a path with ``{label}`` or
        ``{name}`` writes one closed surface per tissue. Written to a temporary, then renamed: an error leaves
        nothing."""
        self._native.write([os.fspath(path)], [format] if format else [], progress)

    def to_meshio(self):
        """A ``meshio.Mesh`` (meshio must be installed): the tets as "tetra"/"tetra10" with cell data "Label",
        and the boundary and interface triangles as "triangle"/"triangle6" with "Label" their inside label and
        "OutsideLabel" their outside one (a tet's OutsideLabel is its label)."""
        import meshio  # noqa: PLC0415 (optional dependency)

        tet_type, face_type = ("tetra", "triangle") if self.order == 1 else ("tetra10", "triangle6")
        labels = self.tet_labels
        return meshio.Mesh(
            np.array(self.points),
            [(tet_type, np.array(self.tets)), (face_type, np.array(self.faces))],
            cell_data={"Label": [np.array(labels), np.array(self.face_labels[:, 0])],
                       "OutsideLabel": [np.array(labels), np.array(self.face_labels[:, 1])]},
        )

    def __repr__(self):
        return (f"<volmesh.Mesh: {len(self.points)} points, {len(self.tets)} {'10-node ' if self.order == 2 else ''}tets, "
                f"{len(self.faces)} faces, labels {sorted(set(self.tet_labels.tolist()))}>")


_SUPPORTED = {np.dtype(t) for t in (np.uint8, np.int8, np.uint16, np.int16, np.uint32, np.int32, np.float32, np.float64)}


def _as_volume_array(array):
    """The array as _volmesh reads it: 3-D, a supported dtype, Fortran-ordered (copied only when needed)."""
    if not isinstance(array, np.ndarray):
        array = np.asanyarray(array)
    if array.ndim != 3:
        raise ValueError(f"volmesh: the array has shape {array.shape}: expected a 3-D image (i, j, k)")
    if min(array.shape) < 1:
        raise ValueError(f"volmesh: the array has shape {array.shape}: every axis needs a voxel")
    dtype = array.dtype
    if dtype == np.bool_:
        array = array.view(np.uint8)
    elif dtype.kind in "iu" and dtype.itemsize == 8:
        lo, hi = (int(array.min()), int(array.max())) if array.size else (0, 0)
        if lo < np.iinfo(np.int32).min or hi > np.iinfo(np.int32).max:
            raise ValueError(f"volmesh: the {dtype} array holds values {lo}..{hi}, beyond int32: convert it to a smaller type")
        array = array.astype(np.int32, order="F")
    elif dtype == np.float16:
        array = array.astype(np.float32, order="F")
    elif dtype.newbyteorder("=") in _SUPPORTED and not dtype.isnative:
        array = array.astype(dtype.newbyteorder("="), order="F")
    elif dtype not in _SUPPORTED:
        raise ValueError(f"volmesh: an array of {dtype} cannot be meshed: expected uint8, int8, uint16, int16, uint32, "
                         "int32, float32 or float64 (bool, int64, uint64 and float16 are converted)")
    if not array.flags.f_contiguous:
        array = np.asfortranarray(array)
    if array.dtype.kind == "f":
        # A sum is finite when every value is (one pass, no temporary); only then the exact search.
        with np.errstate(all="ignore"):
            total = array.sum(dtype=np.float64)
        if not math.isfinite(total):
            bad = ~np.isfinite(array)
            if bad.any():
                i, j, k = (int(x) for x in np.argwhere(bad)[0])
                raise ValueError(f"volmesh: the array holds {int(bad.sum())} non-finite values (NaN or infinite), the first at "
                                 f"[{i}, {j}, {k}] = {array[i, j, k]}")
    return array


def _triple(value, name):
    try:
        values = tuple(float(x) for x in value)
    except TypeError:
        raise ValueError(f"volmesh: {name} must be 3 numbers, got {value!r}") from None
    if len(values) != 3:
        raise ValueError(f"volmesh: {name} must be 3 numbers, got {len(values)}")
    return values


def _geometry(spacing, origin, direction):
    spacing = _triple(spacing, "spacing")
    for a, s in enumerate(spacing):
        if not (math.isfinite(s) and s > 0):
            raise ValueError(f"volmesh: spacing {spacing}: the spacing along axis {'ijk'[a]} must be a positive number of mm")
    origin = _triple(origin, "origin")
    if not all(math.isfinite(x) for x in origin):
        raise ValueError(f"volmesh: origin {origin} must be finite")
    if direction is None:
        direction = np.eye(3)
    direction = np.asarray(direction, dtype=np.float64)
    if direction.shape != (3, 3):
        raise ValueError(f"volmesh: direction must be a 3x3 matrix, got shape {direction.shape}")
    return spacing, origin, [tuple(row) for row in direction.tolist()]


_SIZE_KEYWORDS = {  # keyword -> library field: sizes given must be positive (None: the preset's)
    "facet_size": "facet_size_mm", "facet_distance": "facet_distance_mm", "cell_size": "cell_size_mm",
    "min_size": "min_size_mm",
}
_NUMBER_KEYWORDS = {
    "facet_angle": "facet_angle_deg", "radius_edge": "radius_edge", "smooth": "smooth_sigma_mm",
    "junction_distance": "junction_distance_mm", "boundary_sliver_angle": "boundary_sliver_angle_deg",
    "volume_tolerance": "volume_tolerance", "pump_target_angle": "pump_target_angle_deg",
    "pump_time_limit": "pump_time_limit_s", "iso": "iso",
}
_INT_KEYWORDS = {"min_component_voxels": "min_component_voxels", "max_vertices": "max_vertices", "order": "order",
                 "threads": "threads"}
_BOOL_KEYWORDS = {"lipschitz": "lipschitz_size_field", "no_facet_distance": "no_facet_distance",
                  "no_cell_size": "no_cell_size", "manifold_fix": "manifold_fix", "pump": "pump", "perturb": "perturb"}
_TEXT_KEYWORDS = {"preset": "preset", "sparse": "sparse"}
_PATH_KEYWORDS = {"size_field": "size_field", "facet_size_field": "facet_size_field"}


def _options(kw):
    """mesh()'s keywords as the library's MeshOptions fields (None left out: the library's default)."""
    options = {}

    def number(name, value):
        if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
            raise _invalid(name, f"{name} must be a number, got {value!r}")
        return float(value)

    for name, value in kw.items():
        if value is None:
            continue
        if name in _SIZE_KEYWORDS:
            size = number(name, value)
            if not (math.isfinite(size) and size > 0):
                raise _invalid(name, f"{name} {value} must be a positive number of mm (None: the preset's value)")
            options[_SIZE_KEYWORDS[name]] = size
        elif name in _NUMBER_KEYWORDS:
            options[_NUMBER_KEYWORDS[name]] = number(name, value)
        elif name in _INT_KEYWORDS:
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
                raise _invalid(name, f"{name} must be an integer, got {value!r}")
            options[_INT_KEYWORDS[name]] = int(value)
        elif name in _BOOL_KEYWORDS:
            if not isinstance(value, (bool, np.bool_)):
                raise _invalid(name, f"{name} must be True or False, got {value!r}")
            options[_BOOL_KEYWORDS[name]] = bool(value)
        elif name in _TEXT_KEYWORDS:
            options[_TEXT_KEYWORDS[name]] = str(value)
        elif name in _PATH_KEYWORDS:
            options[_PATH_KEYWORDS[name]] = os.fspath(value)
        elif name == "inside":
            if value not in ("above", "below"):
                raise _invalid(name, f"inside {value!r}: expected 'above' or 'below'")
            options["inside_above"] = value == "above"
        elif name == "labels":
            labels = [int(x) for x in np.atleast_1d(np.asarray(value))]
            if any(not 0 < x <= 65535 for x in labels):
                raise _invalid(name, f"labels {labels}: expected labels in 1..65535")
            options["labels"] = labels
        elif name == "tissues":
            if isinstance(value, dict):
                options["tissue_names"] = {int(label): str(tissue) for label, tissue in value.items()}
            else:
                options["tissues"] = os.fspath(value)
        elif name == "label_size":
            if not isinstance(value, dict):
                raise _invalid(name, f"label_size must be a dict {{label: mm}}, got {value!r}")
            options["label_size_mm"] = {int(label): number(name, mm) for label, mm in value.items()}
        elif name == "series":
            options["dicom_series_uid"] = str(value)
        elif name == "dicom_resample":
            options["dicom_resample"] = bool(value)
        elif name == "segments":
            options["segments"] = [value] if isinstance(value, str) else [str(x) for x in value]
        elif name == "overlap":
            options["overlap"] = str(value)
        else:
            raise TypeError(f"volmesh: unknown keyword {name!r}")
    return options


def _invalid(name, message):
    error = InvalidArgumentError(message)
    error.parameter = name
    return error


def mesh(array, spacing=(1.0, 1.0, 1.0), origin=(0.0, 0.0, 0.0), direction=None, *, iso=None, inside="above",
         labels=None, tissues=None, smooth=None, min_component_voxels=None, facet_angle=None, facet_size=None,
         facet_distance=None, cell_size=None, radius_edge=None, min_size=None, junction_distance=None,
         boundary_sliver_angle=None, volume_tolerance=None, label_size=None, size_field=None, lipschitz=None,
         facet_size_field=None, no_facet_distance=None, no_cell_size=None, max_vertices=None, manifold_fix=None,
         pump=True, perturb=None, pump_target_angle=None, pump_time_limit=None, order=1, preset=None, sparse=None,
         threads=None, progress=None, name="array"):
    """Meshes a 3-D numpy array (``array[i, j, k]``; see the module's help for axes, dtypes and geometry).

    Grey level: ``iso`` (mesh where the value is above it, or below with ``inside="below"``). Label maps:
    ``labels`` (which to mesh; default all non-zero), ``tissues`` ({label: name} or a LABEL NAME table file:
    names in the outputs, and those labels meshed), ``smooth`` (Gaussian sigma, mm), ``min_component_voxels``.
    Sizes in mm, angles in degrees, as ``volmesh mesh``'s options of the same names: ``facet_angle`` (30),
    ``facet_size``, ``facet_distance``, ``cell_size`` (derived from the spacing by ``preset``: coarse, default,
    fine), ``radius_edge`` (2), ``min_size``, ``label_size`` ({label: mm}), ``size_field`` (an image file of
    sizes), ``max_vertices`` (5,000,000), ``pump`` (sliver pumping), ``order`` (1, or 2 for curved 10-node tets).
    ``progress(stage, fraction)`` is called along the way; ``name`` names the array in messages and the report.
    Returns a ``Mesh``.
    """
    volume = _as_volume_array(array)
    spacing, origin, direction = _geometry(spacing, origin, direction)
    options = _options(dict(
        iso=iso, inside=inside, labels=labels, tissues=tissues, smooth=smooth, min_component_voxels=min_component_voxels,
        facet_angle=facet_angle, facet_size=facet_size, facet_distance=facet_distance, cell_size=cell_size,
        radius_edge=radius_edge, min_size=min_size, junction_distance=junction_distance,
        boundary_sliver_angle=boundary_sliver_angle, volume_tolerance=volume_tolerance, label_size=label_size,
        size_field=size_field, lipschitz=lipschitz, facet_size_field=facet_size_field,
        no_facet_distance=no_facet_distance, no_cell_size=no_cell_size, max_vertices=max_vertices,
        manifold_fix=manifold_fix, pump=pump, perturb=perturb, pump_target_angle=pump_target_angle,
        pump_time_limit=pump_time_limit, order=order, preset=preset, sparse=sparse, threads=threads))
    _check_progress(progress)
    return Mesh(_volmesh._mesh_array(volume, spacing, origin, direction, options, progress, str(name)))


def mesh_file(path, *, series=None, dicom_resample=None, segments=None, overlap=None, progress=None, **options):
    """Meshes an image file or DICOM folder as ``volmesh mesh PATH`` does (NRRD, NIfTI, MetaImage, INR, DICOM,
    OpenVDB, 3D Slicer .seg.nrrd): the same keywords as ``mesh`` (not the geometry: the file's), plus ``series``
    (a DICOM SeriesInstanceUID), ``dicom_resample``, and for a segmentation ``segments`` (names to mesh; all by
    default) and ``overlap`` ("refuse", the default, "first" or "last": which segment a voxel in two takes).
    A segmentation's segment names name the tissues. Returns a ``Mesh``."""
    unknown = set(options) - _MESH_KEYWORDS
    if unknown:
        raise TypeError(f"volmesh.mesh_file: unknown keyword {sorted(unknown)[0]!r}")
    _check_progress(progress)
    keywords = dict(options, series=series, dicom_resample=dicom_resample, segments=segments, overlap=overlap)
    return Mesh(_volmesh._mesh_file(os.fspath(path), _options(keywords), progress))


_MESH_KEYWORDS = set(inspect.signature(mesh).parameters) - {"array", "spacing", "origin", "direction", "progress", "name"}


def _check_progress(progress):
    if progress is not None and not callable(progress):
        raise TypeError(f"volmesh: progress must be callable as progress(stage, fraction), got {progress!r}")


def read_image(path, *, series=None, dicom_resample=False):
    """Reads an image file or DICOM folder with volmesh's readers: ``(array, geometry)``, the array indexed
    ``[i, j, k]`` in the file's voxel type (no copy of the decoded voxels), ``geometry`` a dict of ``spacing``,
    ``origin`` and ``direction`` (LPS, mm) that ``mesh(array, **geometry)`` takes. A 3D Slicer segmentation
    comes as its label map (see ``read_segmentation`` for its segments)."""
    array, geometry, _ = _volmesh._read_image(os.fspath(path), series or "", bool(dicom_resample), [], "refuse")
    return array, geometry


def read_segmentation(path, *, segments=None, overlap="refuse"):
    """Reads a 3D Slicer segmentation (.seg.nrrd, 3-D or layered 4-D) into one label map: ``(array, geometry,
    segments)``, ``segments`` a list of dicts (``name``, ``id``, ``label`` in the array, ``layer``,
    ``file_label``, ``color`` rgb 0..1, ``extent``) in the file's order. ``segments=`` selects by name;
    ``overlap`` says which segment a voxel in two selected ones takes ("first", "last"; "refuse" raises
    ``BadDataError`` naming both). ``mesh(array, **geometry, tissues={s["label"]: s["name"] for s in
    segments})`` meshes it with the names."""
    selected = _options({"segments": segments}).get("segments", [])
    return _volmesh._read_image(os.fspath(path), "", False, selected, str(overlap))


_RAS_TO_LPS = np.diag([-1.0, -1.0, 1.0])


def _geometry_of_matrix(matrix, translation, what):
    """spacing, origin, direction of an LPS voxel-to-world matrix (columns: index axes) and translation."""
    matrix = np.asarray(matrix, dtype=np.float64)
    spacing = np.linalg.norm(matrix, axis=0)
    if not np.all(spacing > 0):
        raise ValueError(f"volmesh: {what} has a zero axis: {matrix.tolist()}")
    direction = matrix / spacing
    if not np.allclose(direction.T @ direction, np.eye(3), atol=1e-4):
        raise ValueError(f"volmesh: {what} has shear (its axes are not perpendicular): volmesh meshes images on "
                         "orthogonal grids; resample the image first")
    return {"spacing": tuple(float(s) for s in spacing), "origin": tuple(float(x) for x in translation),
            "direction": [tuple(row) for row in direction.tolist()]}


def from_nibabel(img):
    """``(array, geometry)`` of a nibabel image (NIfTI, ...): the voxels in their stored dtype (``img.dataobj``, not
    ``get_fdata()``, so a label map stays integer) and the geometry of its affine, turned from nibabel's RAS to
    LPS. Trailing axes of length 1 are dropped. nibabel is not imported: any object with ``affine`` and
    ``dataobj`` does."""
    array = np.asanyarray(img.dataobj)
    while array.ndim > 3 and array.shape[-1] == 1:
        array = array[..., 0]
    affine = np.asarray(img.affine, dtype=np.float64)
    lps = _RAS_TO_LPS @ affine[:3, :3]
    return array, _geometry_of_matrix(lps, _RAS_TO_LPS @ affine[:3, 3], "the image's affine")


def from_sitk(img):
    """``(array, geometry)`` of a SimpleITK image, whose origin, spacing and direction are already LPS: the
    array is SimpleITK's ``[k, j, i]`` view transposed to ``[i, j, k]`` (Fortran order, no copy).
    SimpleITK is not imported: the image's own methods are used."""
    import SimpleITK as sitk  # noqa: PLC0415 (optional dependency; only for the array view)

    return sitk.GetArrayViewFromImage(img).T, _sitk_geometry(img)


def _sitk_geometry(img):
    if img.GetDimension() != 3 or img.GetNumberOfComponentsPerPixel() != 1:
        raise ValueError(f"volmesh: the SimpleITK image is {img.GetDimension()}-D with {img.GetNumberOfComponentsPerPixel()} "
                         "components per pixel: expected a 3-D scalar image")
    direction = np.asarray(img.GetDirection(), dtype=np.float64).reshape(3, 3)
    return {"spacing": tuple(img.GetSpacing()), "origin": tuple(img.GetOrigin()), "direction": [tuple(r) for r in direction.tolist()]}
