// The Python module's native part, `volmesh._volmesh`: numpy arrays in and out of the pipeline's
// mesh_image, read_volume and write_mesh_outputs. The public API (argument names, defaults, conversions of
// dtypes and orders, nibabel and SimpleITK images, meshio) is volmesh/__init__.py; this file only converts.
//
// Threads: the GIL is released while meshing; the Reporter takes it back to call the progress callback,
// to log, and (from the calling thread, every 20 ms at most) to run Python's signal handlers, so Ctrl-C
// (KeyboardInterrupt) cancels the run like the command line's SIGINT, and that exception is re-raised.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "volmesh/core/error.hpp"
#include "volmesh/image/io.hpp"
#include "volmesh/mesh/check.hpp"
#include "volmesh/mesh/quality.hpp"
#include "volmesh/mesh_io/report.hpp"
#include "volmesh/pipeline/mesh_case.hpp"

namespace py = pybind11;
using namespace volmesh;

namespace {

// The exception classes of __init__.py, one per ErrorCode, set by _set_error_classes at import.
py::dict& error_classes() {
  static py::dict* classes = new py::dict();  // never destroyed: it outlives the interpreter's teardown order
  return *classes;
}

// The Python name of a library parameter (Error::parameter(), a MeshOptions field), as mesh() spells it.
std::string python_name(const std::string& parameter) {
  static const std::map<std::string, std::string> kNames = {
      {"facet_angle_deg", "facet_angle"},
      {"facet_size_mm", "facet_size"},
      {"facet_distance_mm", "facet_distance"},
      {"cell_size_mm", "cell_size"},
      {"min_size_mm", "min_size"},
      {"junction_distance_mm", "junction_distance"},
      {"boundary_sliver_angle_deg", "boundary_sliver_angle"},
      {"label_size_mm", "label_size"},
      {"smooth_sigma_mm", "smooth"},
      {"pump_target_angle_deg", "pump_target_angle"},
      {"pump_time_limit_s", "pump_time_limit"},
      {"tissue_names", "tissues"},
      {"lipschitz_size_field", "lipschitz"},
      {"formats", "format"},
  };
  const auto it = kNames.find(parameter);
  return it != kNames.end() ? it->second : parameter;
}

// Raises the volmesh.Error subclass of `e`'s code (which carries the code and exit status), with the
// message naming the parameter as mesh() spells it, and that name in `parameter`.
[[noreturn]] void raise_error(const Error& e) {
  const std::string code(to_string(e.code()));
  const std::string parameter = python_name(e.parameter());
  py::object type = error_classes().contains(code) ? error_classes()[code.c_str()] : py::reinterpret_borrow<py::object>(PyExc_RuntimeError);
  py::object error = type(e.message_naming(parameter));
  if (!e.parameter().empty()) error.attr("parameter") = parameter;
  PyErr_SetObject(type.ptr(), error.ptr());
  throw py::error_already_set();
}

// The Reporter of one call: progress to the callback, log lines to Python's logging ("volmesh" logger),
// cancellation from Ctrl-C or from an exception the callback raised (kept and re-raised afterwards).
class PythonReporter final : public Reporter {
 public:
  explicit PythonReporter(py::object progress) : progress_(std::move(progress)), caller_(std::this_thread::get_id()) {}

  void log(LogLevel level, std::string_view message) override {
    py::gil_scoped_acquire gil;
    if (pending_) return;
    try {
      static const int kLevels[] = {10, 20, 30};  // logging.DEBUG, INFO, WARNING
      py::module_::import("logging").attr("getLogger")("volmesh").attr("log")(kLevels[static_cast<int>(level)], std::string(message));
    } catch (py::error_already_set& e) {
      keep(e);
    }
  }

  void progress(std::string_view stage, double fraction, std::string_view detail) override {
    (void)detail;
    if (progress_.is_none() || cancelled_.load()) return;
    // Rate-limited to 20 calls a second within a stage; a new stage and a stage's end always get through.
    const auto now = std::chrono::steady_clock::now();
    {
      std::lock_guard<std::mutex> lock(mutex_);
      const bool new_stage = stage != stage_;
      if (!new_stage && fraction < 1 && now - last_progress_ < std::chrono::milliseconds(50)) return;
      if (!new_stage && fraction < last_fraction_) return;  // never decreasing, as the Reporter promises
      stage_ = std::string(stage);
      last_fraction_ = fraction;
      last_progress_ = now;
    }
    py::gil_scoped_acquire gil;
    try {
      progress_(std::string(stage), fraction);
    } catch (py::error_already_set& e) {
      keep(e);
    }
  }

  bool cancel_requested() const override {
    if (cancelled_.load()) return true;
    // Python runs signal handlers in the main thread only, between bytecodes: with the GIL released for
    // the meshing they would wait for its end. So the calling thread runs them itself from time to time.
    if (std::this_thread::get_id() != caller_) return false;
    const auto now = std::chrono::steady_clock::now();
    if (now - last_signal_check_ < std::chrono::milliseconds(20)) return false;
    last_signal_check_ = now;
    py::gil_scoped_acquire gil;
    if (PyErr_CheckSignals() != 0) keep(py::error_already_set());
    return cancelled_.load();
  }

  // After the call, with the GIL held: re-raises what cancelled the run, if Python raised it.
  void rethrow_pending() {
    if (pending_) {
      pending_->restore();
      pending_.reset();
      throw py::error_already_set();
    }
  }

 private:
  // With the GIL held: the first exception Python raised stops the run and is raised after it.
  void keep(py::error_already_set& e) const {
    if (!pending_) pending_ = std::make_unique<py::error_already_set>(std::move(e));
    cancelled_ = true;
  }
  void keep(py::error_already_set&& e) const { keep(e); }

  py::object progress_;
  std::thread::id caller_;
  mutable std::atomic<bool> cancelled_{false};
  mutable std::unique_ptr<py::error_already_set> pending_;
  std::mutex mutex_;
  std::string stage_;
  double last_fraction_ = 0;
  std::chrono::steady_clock::time_point last_progress_{};
  mutable std::chrono::steady_clock::time_point last_signal_check_{};
};

// Runs `f` with the GIL released and the reporter's Python exception, or the library's error, raised.
template <class F>
auto run_released(PythonReporter& reporter, F&& f) {
  std::optional<decltype(f())> result;
  std::optional<Error> error;
  {
    py::gil_scoped_release release;
    try {
      result.emplace(f());
    } catch (const Error& e) {
      error.emplace(e);
    }
  }
  reporter.rethrow_pending();  // a KeyboardInterrupt or the callback's exception first: it is why the run stopped
  if (error) raise_error(*error);
  return std::move(*result);
}

template <class T>
T get(const py::dict& options, const char* key, T fallback) {
  return options.contains(key) ? options[key].cast<T>() : fallback;
}

// MeshOptions from mesh()'s keywords, already renamed to the library's fields by __init__.py (absent: the
// library's default).
MeshOptions mesh_options(const py::dict& o) {
  MeshOptions options;
  if (o.contains("iso")) options.iso = o["iso"].cast<double>();
  options.inside_above = get(o, "inside_above", options.inside_above);
  options.labels = get(o, "labels", options.labels);
  options.tissues = get(o, "tissues", options.tissues);
  options.tissue_names = get(o, "tissue_names", options.tissue_names);
  options.smooth_sigma_mm = get(o, "smooth_sigma_mm", options.smooth_sigma_mm);
  options.min_component_voxels = get(o, "min_component_voxels", options.min_component_voxels);
  options.sparse = get(o, "sparse", options.sparse);
  options.preset = get(o, "preset", options.preset);
  options.facet_angle_deg = get(o, "facet_angle_deg", options.facet_angle_deg);
  options.facet_size_mm = get(o, "facet_size_mm", options.facet_size_mm);
  options.facet_distance_mm = get(o, "facet_distance_mm", options.facet_distance_mm);
  options.cell_size_mm = get(o, "cell_size_mm", options.cell_size_mm);
  options.radius_edge = get(o, "radius_edge", options.radius_edge);
  options.min_size_mm = get(o, "min_size_mm", options.min_size_mm);
  options.junction_distance_mm = get(o, "junction_distance_mm", options.junction_distance_mm);
  options.boundary_sliver_angle_deg = get(o, "boundary_sliver_angle_deg", options.boundary_sliver_angle_deg);
  if (o.contains("volume_tolerance")) options.volume_tolerance = o["volume_tolerance"].cast<double>();
  options.max_vertices = get(o, "max_vertices", options.max_vertices);
  options.label_size_mm = get(o, "label_size_mm", options.label_size_mm);
  options.size_field = get(o, "size_field", options.size_field);
  options.lipschitz_size_field = get(o, "lipschitz_size_field", options.lipschitz_size_field);
  options.facet_size_field = get(o, "facet_size_field", options.facet_size_field);
  options.no_facet_distance = get(o, "no_facet_distance", options.no_facet_distance);
  options.no_cell_size = get(o, "no_cell_size", options.no_cell_size);
  options.manifold_fix = get(o, "manifold_fix", options.manifold_fix);
  options.pump = get(o, "pump", options.pump);
  options.pump_target_angle_deg = get(o, "pump_target_angle_deg", options.pump_target_angle_deg);
  options.pump_time_limit_s = get(o, "pump_time_limit_s", options.pump_time_limit_s);
  options.perturb = get(o, "perturb", options.perturb);
  options.order = get(o, "order", options.order);
  options.threads = get(o, "threads", options.threads);
  options.dicom_series_uid = get(o, "dicom_series_uid", options.dicom_series_uid);
  options.dicom_resample = get(o, "dicom_resample", options.dicom_resample);
  options.segments = get(o, "segments", options.segments);
  options.overlap = get(o, "overlap", options.overlap);
  return options;
}

// The image geometry of mesh()'s spacing, origin and direction (LPS, mm), refused with ValueError when
// it is not one (a zero or negative spacing, a direction that is not a rotation or reflection).
ImageGeometry geometry_of(const py::array& array, const std::array<double, 3>& spacing, const std::array<double, 3>& origin,
                          const std::array<std::array<double, 3>, 3>& direction) {
  ImageGeometry g;
  for (int a = 0; a < 3; ++a) {
    g.size[static_cast<std::size_t>(a)] = array.shape(a);
    g.spacing_mm[a] = spacing[static_cast<std::size_t>(a)];
    g.origin_mm[a] = origin[static_cast<std::size_t>(a)];
    for (int r = 0; r < 3; ++r) g.direction.m[r][a] = direction[static_cast<std::size_t>(r)][static_cast<std::size_t>(a)];
  }
  try {
    g.validate("the array's geometry");
  } catch (const Error& e) {
    throw py::value_error(e.what());
  }
  return g;
}

// A borrowed volume of a Fortran-ordered (i fastest) 3-D array, x-fastest as Volume stores it. The array
// outlives the volume: both live only through the call that made it, and the caller holds the array.
Volume borrowed_volume(const py::array& array, const ImageGeometry& g) {
  const auto view = [&](auto tag) {
    using T = decltype(tag);
    return Volume::borrow(g, static_cast<const T*>(array.data()), nullptr);
  };
  // By kind and size: numpy has several dtype objects for one C type (int32 and intc...), and __init__.py
  // has made the byte order native.
  const py::dtype dtype = array.dtype();
  const char kind = dtype.kind();
  const auto size = dtype.itemsize();
  if (kind == 'u' && size == 1) return view(std::uint8_t{});
  if (kind == 'i' && size == 1) return view(std::int8_t{});
  if (kind == 'u' && size == 2) return view(std::uint16_t{});
  if (kind == 'i' && size == 2) return view(std::int16_t{});
  if (kind == 'u' && size == 4) return view(std::uint32_t{});
  if (kind == 'i' && size == 4) return view(std::int32_t{});
  if (kind == 'f' && size == 4) return view(float{});
  if (kind == 'f' && size == 8) return view(double{});
  throw py::value_error("volmesh: an array of " + py::cast<std::string>(py::str(static_cast<const py::handle&>(dtype))) +
                        " cannot be meshed: expected uint8, int8, uint16, int16, uint32, int32, float32 or float64");
}

// A mesh and its report, as Python sees them.
struct PyMesh {
  std::shared_ptr<const MeshResult> result;
};

py::array_t<double> points_of(const TetMesh& mesh) {
  py::array_t<double> points({static_cast<py::ssize_t>(mesh.node_count()), py::ssize_t{3}});
  auto p = points.mutable_unchecked<2>();
  for (std::size_t n = 0; n < mesh.node_count(); ++n) {
    const Vec3 x = mesh.node(n);
    for (int a = 0; a < 3; ++a) p(static_cast<py::ssize_t>(n), a) = x[a];
  }
  return points;
}

py::array_t<std::int64_t> tets_of(const TetMesh& mesh) {
  const py::ssize_t nodes = mesh.quadratic() ? 10 : 4;
  py::array_t<std::int64_t> tets({static_cast<py::ssize_t>(mesh.tets.size()), nodes});
  auto t = tets.mutable_unchecked<2>();
  for (std::size_t k = 0; k < mesh.tets.size(); ++k) {
    const auto ids = mesh.tet_nodes(k);
    for (py::ssize_t c = 0; c < nodes; ++c) t(static_cast<py::ssize_t>(k), c) = static_cast<std::int64_t>(ids[static_cast<std::size_t>(c)]);
  }
  return tets;
}

py::array_t<std::int64_t> faces_of(const TetMesh& mesh) {
  const py::ssize_t nodes = mesh.quadratic() ? 6 : 3;
  py::array_t<std::int64_t> faces({static_cast<py::ssize_t>(mesh.faces.size()), nodes});
  auto f = faces.mutable_unchecked<2>();
  for (std::size_t k = 0; k < mesh.faces.size(); ++k) {
    const auto ids = mesh.face_nodes(k);
    for (py::ssize_t c = 0; c < nodes; ++c) f(static_cast<py::ssize_t>(k), c) = static_cast<std::int64_t>(ids[static_cast<std::size_t>(c)]);
  }
  return faces;
}

py::array_t<std::int32_t> tet_labels_of(const TetMesh& mesh) {
  py::array_t<std::int32_t> labels(static_cast<py::ssize_t>(mesh.tets.size()));
  auto l = labels.mutable_unchecked<1>();
  for (std::size_t k = 0; k < mesh.tets.size(); ++k) l(static_cast<py::ssize_t>(k)) = mesh.tets[k].label;
  return labels;
}

py::array_t<std::int32_t> face_labels_of(const TetMesh& mesh) {
  py::array_t<std::int32_t> labels({static_cast<py::ssize_t>(mesh.faces.size()), py::ssize_t{2}});
  auto l = labels.mutable_unchecked<2>();
  for (std::size_t k = 0; k < mesh.faces.size(); ++k) {
    l(static_cast<py::ssize_t>(k), 0) = mesh.faces[k].inside;
    l(static_cast<py::ssize_t>(k), 1) = mesh.faces[k].outside;
  }
  return labels;
}

// A numpy array over a Volume's own voxels (Fortran order: i fastest), which it keeps alive: no copy.
py::array array_of(Volume volume) {
  auto owner = std::make_unique<Volume>(std::move(volume));
  const ImageGeometry& g = owner->geometry();
  const std::size_t item = byte_size(owner->type());
  const std::vector<py::ssize_t> shape = {g.size[0], g.size[1], g.size[2]};
  const std::vector<py::ssize_t> strides = {static_cast<py::ssize_t>(item), static_cast<py::ssize_t>(item * g.size[0]),
                                            static_cast<py::ssize_t>(item * g.size[0] * g.size[1])};
  const auto dtype = owner->visit([](const auto& voxels) { return py::dtype::of<typename std::decay_t<decltype(voxels)>::value_type>(); });
  void* data = owner->data();
  py::capsule keeper(owner.release(), [](void* v) { delete static_cast<Volume*>(v); });
  return py::array(dtype, shape, strides, data, keeper);
}

py::dict geometry_dict(const ImageGeometry& g) {
  py::list direction;
  for (int r = 0; r < 3; ++r) direction.append(py::make_tuple(g.direction.m[r][0], g.direction.m[r][1], g.direction.m[r][2]));
  py::dict d;
  d["spacing"] = py::make_tuple(g.spacing_mm.x, g.spacing_mm.y, g.spacing_mm.z);
  d["origin"] = py::make_tuple(g.origin_mm.x, g.origin_mm.y, g.origin_mm.z);
  d["direction"] = direction;
  return d;
}

}  // namespace

PYBIND11_MODULE(_volmesh, m) {
  m.doc() = "volmesh's native part: use the volmesh package (volmesh.mesh, volmesh.mesh_file, volmesh.read_image)";
  m.attr("__version__") = std::string(volmesh_version());

  m.def("_set_error_classes", [](py::dict classes) { error_classes() = classes; });

  py::class_<PyMesh>(m, "_Mesh")
      .def_property_readonly("points", [](const PyMesh& self) { return points_of(self.result->mesh); })
      .def_property_readonly("tets", [](const PyMesh& self) { return tets_of(self.result->mesh); })
      .def_property_readonly("tet_labels", [](const PyMesh& self) { return tet_labels_of(self.result->mesh); })
      .def_property_readonly("faces", [](const PyMesh& self) { return faces_of(self.result->mesh); })
      .def_property_readonly("face_labels", [](const PyMesh& self) { return face_labels_of(self.result->mesh); })
      .def_property_readonly("order", [](const PyMesh& self) { return self.result->mesh.quadratic() ? 2 : 1; })
      .def("report_json", [](const PyMesh& self) { return to_json(self.result->report); })
      .def("check_json",
           [](const PyMesh& self) {
             std::string json;
             {
               py::gil_scoped_release release;
               json = quality_json(quality_report(self.result->mesh, 0), check_mesh(self.result->mesh, null_reporter(), 0));  // every core: same figures
             }
             return json;
           })
      .def("write", [](const PyMesh& self, const std::vector<std::filesystem::path>& paths, const std::vector<std::string>& formats, py::object progress) {
        PythonReporter reporter(std::move(progress));
        run_released(reporter, [&] {
          write_mesh_outputs(*self.result, paths, formats, reporter);
          return 0;
        });
      });

  m.def("_mesh_array", [](py::array array, std::array<double, 3> spacing, std::array<double, 3> origin, std::array<std::array<double, 3>, 3> direction,
                          py::dict options, py::object progress, std::string source) {
    if (array.ndim() != 3) throw py::value_error("volmesh: the array has " + std::to_string(array.ndim()) + " dimensions; expected a 3-D image");
    if (!(array.flags() & py::array::f_style)) throw py::value_error("volmesh: internal: the array must be Fortran-ordered here");
    const ImageGeometry g = geometry_of(array, spacing, origin, direction);
    Volume volume = borrowed_volume(array, g);
    const MeshOptions o = mesh_options(options);
    PythonReporter reporter(std::move(progress));
    return PyMesh{std::make_shared<const MeshResult>(run_released(reporter, [&] { return mesh_image(std::move(volume), source, o, reporter); }))};
  });

  m.def("_mesh_file", [](const std::filesystem::path& path, py::dict options, py::object progress) {
    const MeshOptions o = mesh_options(options);
    PythonReporter reporter(std::move(progress));
    return PyMesh{std::make_shared<const MeshResult>(run_released(reporter, [&] { return mesh_image(path, o, reporter); }))};
  });

  // (array, geometry, segments): segments is a list of dicts for a 3D Slicer segmentation, else empty.
  m.def("_read_image", [](const std::filesystem::path& path, std::string series, bool dicom_resample, std::vector<std::string> segments,
                          std::string overlap) {
    ReadOptions read;
    read.dicom_series_uid = std::move(series);
    read.dicom_resample = dicom_resample;
    read.segments = std::move(segments);
    PythonReporter reporter{py::none()};
    ReadNotes notes;
    Volume volume = run_released(reporter, [&] {
      read.overlap = overlap_rule(overlap);
      return read_volume(path, read, &notes);
    });
    const py::dict geometry = geometry_dict(volume.geometry());
    py::list table;
    for (const Segment& s : notes.segments) {
      py::dict d;
      d["name"] = s.name;
      d["id"] = s.id;
      d["label"] = s.label;
      d["layer"] = s.layer;
      d["file_label"] = s.file_label;
      d["color"] = py::make_tuple(s.color_rgb[0], s.color_rgb[1], s.color_rgb[2]);
      d["extent"] = py::make_tuple(s.extent[0], s.extent[1], s.extent[2], s.extent[3], s.extent[4], s.extent[5]);
      table.append(d);
    }
    return py::make_tuple(array_of(std::move(volume)), geometry, table);
  });
}
