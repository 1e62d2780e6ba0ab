// OpenVDB stays in this file. Its exceptions are translated to volmesh::Error naming the file or source.
#include "volmesh/oracle_vdb/vdb_oracle.hpp"

#include <openvdb/openvdb.h>
#include <openvdb/tools/Activate.h>
#include <openvdb/tools/ChangeBackground.h>
#include <openvdb/tools/Prune.h>

#include <algorithm>
#include <utility>
#include <cmath>
#include <limits>
#include <map>
#include <mutex>
#include <set>
#include <tuple>

#include "volmesh/core/atomic_file.hpp"
#include "volmesh/core/error.hpp"
#include "volmesh/core/input_file.hpp"
#include "volmesh/core/union_find.hpp"
#include "volmesh/image/summary.hpp"
#include "volmesh/oracle/detail/cell_oracles.hpp"
#include "vdb_check.hpp"


namespace volmesh {

namespace {

using openvdb::Coord;
using openvdb::CoordBBox;

void initialize_openvdb() {
  static std::once_flag once;
  std::call_once(once, [] { openvdb::initialize(); });
}

// Unregistered accessors: registering one with its tree takes a lock, too slow per oracle call, and the
// trees are never modified after construction.
template <class Grid>
using Reader = openvdb::tree::ValueAccessor<const typename Grid::TreeType, false>;

// Index -> world of a volmesh geometry as an OpenVDB transform (row vectors: world = index * M).
openvdb::math::Transform::Ptr transform_of(const ImageGeometry& g) {
  openvdb::math::Mat4d m = openvdb::math::Mat4d::identity();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) m(r, c) = g.direction.m[c][r] * g.spacing_mm[r];
  for (int c = 0; c < 3; ++c) m(3, c) = g.origin_mm[c];
  return openvdb::math::Transform::createLinearTransform(m);
}

// The geometry of the image whose voxel (0, 0, 0) is OpenVDB coordinate `offset` and which spans `size`.
ImageGeometry geometry_of(const openvdb::math::Transform& t, const Coord& offset, const Coord& size, const std::string& source) {
  if (!t.isLinear()) throw Error(ErrorCode::BadData, source + ": grid transform is not linear (frustum grids are not supported)");
  const openvdb::math::Mat4d m = t.baseMap()->getAffineMap()->getMat4();
  ImageGeometry g;
  for (int r = 0; r < 3; ++r) {
    const Vec3 axis{m(r, 0), m(r, 1), m(r, 2)};
    g.spacing_mm[r] = norm(axis);
    for (int c = 0; c < 3; ++c) g.direction.m[c][r] = axis[c] / g.spacing_mm[r];
    g.size[r] = size[r];
  }
  const openvdb::Vec3d origin = t.indexToWorld(offset);
  g.origin_mm = {origin.x(), origin.y(), origin.z()};
  g.validate(source);
  return g;
}

// One seed per connected set of boundary voxels (object voxels with a face neighbour of another class):
// each boundary surface component gets at least one. `class_at(coord)` is the class of a voxel (0 outside).
// The sets are face-connected components, found by union-find over the boundary voxels sorted by (z, y, x):
// memory in proportion to the boundary. (A mask grid per set, OpenVDB's extractActiveVoxelSegmentMasks,
// took 1.6 GB on a synthetic CT's bones: a sloped surface's boundary voxels touch only along edges, so its
// sets are thousands.)
template <class Grid, class ClassAt>
std::vector<SurfaceSeed> sparse_seeds(const Oracle& oracle, const Grid& grid, const ClassAt& class_at, const Coord& offset,
                                      Vec3 spacing) {
  static const Coord kFaces[6] = {Coord(1, 0, 0), Coord(-1, 0, 0), Coord(0, 1, 0), Coord(0, -1, 0), Coord(0, 0, 1), Coord(0, 0, -1)};
  std::vector<Coord> boundary;
  const auto visit_voxel = [&](const Coord& v) {
    const auto c = class_at(v);
    if (c == 0) return;
    for (const Coord& f : kFaces)
      if (class_at(v + f) != c) {
        boundary.push_back(v);
        return;
      }
  };
  for (auto it = grid.cbeginValueOn(); it; ++it) {
    if (it.isVoxelValue()) {
      visit_voxel(it.getCoord());
      continue;
    }
    // A tile is uniform: only its border voxels can have a neighbour of another class.
    const CoordBBox box = it.getBoundingBox();
    for (int axis = 0; axis < 3; ++axis)
      for (const int side : {box.min()[axis], box.max()[axis]}) {
        CoordBBox face = box;
        face.min()[axis] = face.max()[axis] = side;
        for (auto v = face.begin(); v; ++v) visit_voxel(*v);
      }
  }
  const auto zyx = [](const Coord& a, const Coord& b) { return std::make_tuple(a.z(), a.y(), a.x()) < std::make_tuple(b.z(), b.y(), b.x()); };
  std::sort(boundary.begin(), boundary.end(), zyx);
  boundary.erase(std::unique(boundary.begin(), boundary.end()), boundary.end());
  SmallestRootSets sets(boundary.size());
  for (std::size_t n = 0; n < boundary.size(); ++n)
    for (const Coord& f : {kFaces[0], kFaces[2], kFaces[4]}) {
      const Coord q = boundary[n] + f;
      const auto at = std::lower_bound(boundary.begin() + static_cast<std::ptrdiff_t>(n), boundary.end(), q, zyx);
      if (at != boundary.end() && *at == q) sets.unite(static_cast<std::uint32_t>(n), static_cast<std::uint32_t>(at - boundary.begin()));
    }
  // Each set's smallest voxel (z, then y, then x), its root, in that order: a deterministic choice and order.
  std::vector<Coord> starts;
  for (std::size_t n = 0; n < boundary.size(); ++n)
    if (sets.root(static_cast<std::uint32_t>(n)) == n) starts.push_back(boundary[n]);

  const auto grid_point = [&](const Coord& c) {
    return Vec3{(c.x() - offset.x()) * spacing.x, (c.y() - offset.y()) * spacing.y, (c.z() - offset.z()) * spacing.z};
  };
  std::vector<SurfaceSeed> seeds;
  std::vector<Crossing> cut;
  for (const Coord& v : starts)
    for (const Coord& f : kFaces) {
      if (class_at(v + f) == class_at(v)) continue;
      cut.clear();
      oracle.crossings(grid_point(v), grid_point(v + f), cut);
      if (cut.empty()) continue;
      seeds.push_back({cut.front().point, std::max(cut.front().before, cut.front().after), std::min(cut.front().before, cut.front().after)});
      break;
    }
  return seeds;
}

Box3 grid_box(const CoordBBox& active, const Coord& offset, Vec3 spacing) {
  // One voxel beyond the object voxels holds the whole object (convex combinations in each cell).
  Box3 box;
  for (int a = 0; a < 3; ++a) {
    box.lo[a] = (active.min()[a] - offset[a] - 1) * spacing[a];
    box.hi[a] = (active.max()[a] - offset[a] + 1) * spacing[a];
  }
  return box;
}

class SparseGreyOracle final : public Oracle {
  // (Defined first: the members below deduce its return type.) Padded node (i, j, k) is image voxel (i - 1, j - 1, k - 1), OpenVDB coordinate offset + that.
  auto nodes(Reader<openvdb::FloatGrid>& reader) const {
    return [this, &reader](std::int64_t i, std::int64_t j, std::int64_t k) {
      const Coord c(static_cast<int>(i - 1) + offset_.x(), static_cast<int>(j - 1) + offset_.y(), static_cast<int>(k - 1) + offset_.z());
      return sign_ * (static_cast<double>(reader.getValue(c)) - iso_);
    };
  }

 public:
  // The grid's background is the outside value: beyond the stored voxels f is that value, as beyond the
  // dense oracle's image.
  SparseGreyOracle(openvdb::FloatGrid::Ptr grid, const ImageGeometry& geometry, const Coord& offset, const GreyOracleOptions& options)
      : values_(std::move(grid)), grid_(geometry), offset_(offset), iso_(options.iso), sign_(options.inside_above ? 1.0 : -1.0),
        outside_value_(values_->background()), label_(options.label) {
    // The object box: active voxels on the object's side.
    CoordBBox inside;
    for (auto it = values_->cbeginValueOn(); it; ++it)
      if (sign_ * (static_cast<double>(*it) - iso_) > 0) inside.expand(it.getBoundingBox());
    box_ = grid_box(inside, offset_, geometry.spacing_mm);
  }

  Label subdomain_at(Vec3 p) const override {
    Reader<openvdb::FloatGrid> reader(values_->tree());
    return detail::grey_g_at(grid_, nodes(reader), g_outside(), p) > 0 ? label_ : 0;
  }
  void crossings(Vec3 a, Vec3 b, std::vector<Crossing>& out) const override {
    Reader<openvdb::FloatGrid> reader(values_->tree());
    detail::grey_crossings(grid_, nodes(reader), g_outside(), label_, a, b, out);
  }
  Box3 bounding_box() const override { return box_; }
  std::vector<SurfaceSeed> seeds() const override {
    Reader<openvdb::FloatGrid> reader(values_->tree());
    const auto class_at = [&](const Coord& c) { return sign_ * (static_cast<double>(reader.getValue(c)) - iso_) > 0 ? 1 : 0; };
    return sparse_seeds(*this, *values_, class_at, offset_, grid_.spacing());
  }
  std::vector<Label> labels() const override { return {label_}; }
  Vec3 grid_to_world(Vec3 p) const override { return grid_.to_world(p); }

 private:
  double g_outside() const { return sign_ * (outside_value_ - iso_); }

  openvdb::FloatGrid::Ptr values_;
  detail::PaddedGrid grid_;
  Coord offset_;
  double iso_, sign_, outside_value_;
  Label label_;
  Box3 box_;
};

// Label classes in an Int32Grid: class 0 background, c >= 1 the c-th selected label in increasing order
// (the dense oracle's numbering, so ties break the same way).
class SparseLabelOracle final : public Oracle {
  // The class at padded node (i, j, k), as for the grey oracle.
  auto nodes(Reader<openvdb::Int32Grid>& reader) const {
    return [this, &reader](std::int64_t i, std::int64_t j, std::int64_t k) {
      const Coord c(static_cast<int>(i - 1) + offset_.x(), static_cast<int>(j - 1) + offset_.y(), static_cast<int>(k - 1) + offset_.z());
      return static_cast<std::uint16_t>(reader.getValue(c));
    };
  }

 public:
  SparseLabelOracle(openvdb::Int32Grid::Ptr classes, const ImageGeometry& geometry, const Coord& offset, std::vector<Label> label_of_class)
      : classes_(std::move(classes)), grid_(geometry), offset_(offset), label_of_class_(std::move(label_of_class)) {
    box_ = grid_box(classes_->evalActiveVoxelBoundingBox(), offset_, geometry.spacing_mm);
  }

  Label subdomain_at(Vec3 p) const override {
    Reader<openvdb::Int32Grid> reader(classes_->tree());
    return label_of_class_[detail::label_class_at(grid_, nodes(reader), p)];
  }
  void crossings(Vec3 a, Vec3 b, std::vector<Crossing>& out) const override {
    Reader<openvdb::Int32Grid> reader(classes_->tree());
    detail::label_crossings(grid_, nodes(reader), label_of_class_, a, b, out);
  }
  Box3 bounding_box() const override { return box_; }
  std::vector<SurfaceSeed> seeds() const override {
    Reader<openvdb::Int32Grid> reader(classes_->tree());
    const auto class_at = [&](const Coord& c) { return reader.getValue(c); };
    return sparse_seeds(*this, *classes_, class_at, offset_, grid_.spacing());
  }
  std::vector<Label> labels() const override { return {label_of_class_.begin() + 1, label_of_class_.end()}; }
  Vec3 grid_to_world(Vec3 p) const override { return grid_.to_world(p); }

 private:
  openvdb::Int32Grid::Ptr classes_;
  detail::PaddedGrid grid_;
  Coord offset_;
  std::vector<Label> label_of_class_;
  Box3 box_;
};

// Rewrites label values as classes in place, tiles included; unselected labels become inactive background.
void relabel(openvdb::Int32Grid& grid, const std::vector<Label>& label_of_class) {
  std::map<Label, std::int32_t> class_of;
  for (std::size_t c = 1; c < label_of_class.size(); ++c) class_of[label_of_class[c]] = static_cast<std::int32_t>(c);
  for (auto it = grid.beginValueOn(); it; ++it) {
    const auto found = class_of.find(*it);
    if (found != class_of.end()) {
      it.setValue(found->second);
    } else {
      it.setValue(0);
      it.setValueOff();
    }
  }
  openvdb::tools::prune(grid.tree());
  openvdb::tools::pruneInactive(grid.tree());
}

std::unique_ptr<Oracle> label_oracle_from_grid(openvdb::Int32Grid::Ptr grid, const ImageGeometry& geometry, const Coord& offset,
                                               const LabelOracleOptions& options, const std::string& source) {
  if (options.smooth_sigma_mm != 0)
    throw Error(ErrorCode::InvalidArgument, source + ": the sparse (OpenVDB) label oracle has no smoothing yet; use the dense oracle "
                                                     "or smoothing 0");
  std::set<Label> values;
  for (auto it = grid->cbeginValueOn(); it; ++it)
    if (*it != 0) values.insert(*it);
  const std::vector<Label> label_of_class = label_classes({values.begin(), values.end()}, options, source);
  relabel(*grid, label_of_class);
  return std::make_unique<SparseLabelOracle>(std::move(grid), geometry, offset, label_of_class);
}

}  // namespace

namespace {

// Streams a grey-level image slice by slice into the narrow-band FloatGrid of make_sparse_grey_oracle,
// holding only the 2 r + 2 slices the band around a slice depends on (r = narrow_band_vox), so that neither
// a float copy of the image nor a mask of it exists. The outside value depends on the image's range, known
// only once every slice has passed: until then the grid's background is 0 and interior voxels hold a
// placeholder on the object's side, both rewritten at the end (finish).
class GreyBandBuilder {
 public:
  GreyBandBuilder(const ImageGeometry& geometry, const GreyOracleOptions& options, int narrow_band_vox, std::string source)
      : nx_(geometry.size[0]), ny_(geometry.size[1]), nz_(geometry.size[2]), r_(narrow_band_vox), ring_(2 * narrow_band_vox + 2),
        sign_(options.inside_above ? 1.0 : -1.0), iso_(options.iso), options_(options), source_(std::move(source)),
        grid_(openvdb::FloatGrid::create(0.0f)), accessor_(grid_->getAccessor()) {
    const std::size_t slice = static_cast<std::size_t>(nx_ * ny_);
    values_.assign(static_cast<std::size_t>(ring_), std::vector<float>(slice));
    inside_.assign(static_cast<std::size_t>(ring_), std::vector<std::uint8_t>(slice));
    surface_.assign(static_cast<std::size_t>(ring_), std::vector<std::uint8_t>(slice));
    column_.resize(slice);
    row_.resize(slice);
  }

  // Slice k (the next one) of the image, x fastest.
  template <class T>
  void add(const T* voxels) {
    std::vector<float>& v = values_[slot(next_)];
    std::vector<std::uint8_t>& in = inside_[slot(next_)];
    double lo = min_, hi = max_;
    for (std::int64_t n = 0; n < nx_ * ny_; ++n) {
      const double x = static_cast<double>(voxels[n]);
      if (!std::isfinite(x)) {
        if (first_bad_ < 0) first_bad_ = next_ * nx_ * ny_ + n;
        ++bad_;
        continue;
      }
      lo = std::min(lo, x);
      hi = std::max(hi, x);
      v[static_cast<std::size_t>(n)] = static_cast<float>(x);
      in[static_cast<std::size_t>(n)] = sign_ * (static_cast<double>(static_cast<float>(x)) - iso_) > 0;
    }
    min_ = lo;
    max_ = hi;
    if (next_ > 0) mark_surface(next_ - 1);
    if (next_ - 1 - r_ >= 0) emit(next_ - 1 - r_);
    ++next_;
    // Uniform interiors collapse to tiles before the next slices arrive.
    if (next_ % 64 == 0) openvdb::tools::prune(grid_->tree());
  }

  std::unique_ptr<Oracle> finish(const ImageGeometry& geometry) {
    if (next_ != nz_) throw Error(ErrorCode::Internal, source_ + ": slabs ended at k = " + std::to_string(next_));
    if (bad_ > 0)
      throw Error(ErrorCode::BadData, source_ + ": " + std::to_string(bad_) + " voxels are NaN or infinite (first at index " +
                                          std::to_string(first_bad_ % nx_) + "," + std::to_string(first_bad_ / nx_ % ny_) + "," +
                                          std::to_string(first_bad_ / (nx_ * ny_)) + ")");
    const double outside = resolve_outside_value(min_, max_, options_, source_);
    mark_surface(nz_ - 1);
    for (std::int64_t k = std::max<std::int64_t>(0, nz_ - 1 - r_); k < nz_; ++k) emit(k);
    // Interior voxels beyond the band take the extreme value on the object's side; voxels equal to the
    // outside value need not be stored (they read as the background).
    const float interior = static_cast<float>(options_.inside_above ? max_ : min_);
    for (auto it = grid_->tree().beginValueOn(); it; ++it)
      if (*it == placeholder()) it.setValue(interior);
    openvdb::tools::changeBackground(grid_->tree(), static_cast<float>(outside));
    openvdb::tools::deactivate(*grid_, static_cast<float>(outside));
    openvdb::tools::prune(grid_->tree());
    openvdb::tools::pruneInactive(grid_->tree());
    grid_->setTransform(transform_of(geometry));
    return std::make_unique<SparseGreyOracle>(grid_, geometry, Coord(0, 0, 0), options_);
  }

 private:
  // A placeholder on the object's side of any isovalue, for the interior beyond the band.
  float placeholder() const { return sign_ > 0 ? std::numeric_limits<float>::max() : std::numeric_limits<float>::lowest(); }

  std::size_t slot(std::int64_t k) const { return static_cast<std::size_t>(k % ring_); }
  bool inside(std::int64_t k, std::size_t n) const { return inside_[slot(k)][n] != 0; }

  // Surface voxels of slice k (needs slice k + 1): those with a face neighbour (+x, +y or +z) on the other
  // side of iso, and the object's voxels on the image border, whose cells with the padding are crossed too.
  void mark_surface(std::int64_t k) {
    std::vector<std::uint8_t>& s = surface_[slot(k)];
    const std::uint8_t* here = inside_[slot(k)].data();
    const std::uint8_t* above = k + 1 < nz_ ? inside_[slot(k + 1)].data() : nullptr;
    for (std::int64_t j = 0; j < ny_; ++j)
      for (std::int64_t i = 0; i < nx_; ++i) {
        const std::size_t n = static_cast<std::size_t>(i + nx_ * j);
        const std::uint8_t in = here[n];
        const bool border = i == 0 || j == 0 || k == 0 || i == nx_ - 1 || j == ny_ - 1 || k == nz_ - 1;
        s[n] = (border && in) || (i + 1 < nx_ && here[n + 1] != in) || (j + 1 < ny_ && here[n + static_cast<std::size_t>(nx_)] != in) ||
               (above && above[n] != in);
      }
  }

  // Writes slice k: exact values within r voxels (a cube) of a surface voxel, else the placeholder inside
  // and nothing outside. The cube is the product of windows along z, x and y, taken one after the other.
  void emit(std::int64_t k) {
    if (r_ == 0) {
      std::fill(row_.begin(), row_.end(), 1);
    } else {
      std::fill(column_.begin(), column_.end(), 0);
      for (std::int64_t d = std::max<std::int64_t>(0, k - r_); d <= std::min(nz_ - 1, k + r_); ++d) {
        const std::vector<std::uint8_t>& s = surface_[slot(d)];
        for (std::size_t n = 0; n < column_.size(); ++n) column_[n] |= s[n];
      }
      for (std::int64_t j = 0; j < ny_; ++j) {
        std::int64_t last = -2 * r_ - 1;  // the last surface voxel at or before i: in at's window if >= at - r
        for (std::int64_t i = 0; i < nx_ + r_; ++i) {
          if (i < nx_ && column_[static_cast<std::size_t>(i + nx_ * j)]) last = i;
          const std::int64_t at = i - r_;  // its window [at - r, at + r] ends at i
          if (at < 0) continue;
          row_[static_cast<std::size_t>(at + nx_ * j)] = last >= at - r_;
        }
      }
      std::fill(column_.begin(), column_.end(), 0);
      for (std::int64_t j = 0; j < ny_; ++j)
        for (std::int64_t d = std::max<std::int64_t>(0, j - r_); d <= std::min(ny_ - 1, j + r_); ++d)
          for (std::int64_t i = 0; i < nx_; ++i) column_[static_cast<std::size_t>(i + nx_ * j)] |= row_[static_cast<std::size_t>(i + nx_ * d)];
      row_.swap(column_);
    }
    const std::vector<float>& v = values_[slot(k)];
    for (std::int64_t j = 0; j < ny_; ++j)
      for (std::int64_t i = 0; i < nx_; ++i) {
        const std::size_t n = static_cast<std::size_t>(i + nx_ * j);
        const Coord c(static_cast<int>(i), static_cast<int>(j), static_cast<int>(k));
        if (row_[n]) {
          accessor_.setValue(c, v[n]);
        } else if (inside(k, n)) {
          accessor_.setValue(c, placeholder());
        }
      }
  }

  std::int64_t nx_, ny_, nz_, r_, ring_;
  double sign_, iso_;
  GreyOracleOptions options_;
  std::string source_;
  openvdb::FloatGrid::Ptr grid_;
  openvdb::FloatGrid::Accessor accessor_;
  std::vector<std::vector<float>> values_;          // the ring of slices' values
  std::vector<std::vector<std::uint8_t>> inside_;   // and whether each voxel is on the object's side
  std::vector<std::vector<std::uint8_t>> surface_;  // the ring of slices' surface voxels
  std::vector<std::uint8_t> column_, row_;          // the band of the slice being written, in steps
  std::int64_t next_ = 0;                           // the next slice to arrive
  double min_ = std::numeric_limits<double>::infinity(), max_ = -std::numeric_limits<double>::infinity();
  std::int64_t bad_ = 0, first_bad_ = -1;
};

}  // namespace

std::unique_ptr<Oracle> build_sparse_grey_oracle(const ImageGeometry& geometry, const std::function<void(const SlabSink&)>& produce,
                                                 const GreyOracleOptions& options, const std::string& source, int narrow_band_vox) {
  initialize_openvdb();
  geometry.validate(source);
  if (narrow_band_vox < 0) throw Error(ErrorCode::InvalidArgument, source + ": narrow band of " + std::to_string(narrow_band_vox) + " voxels");
  GreyBandBuilder builder(geometry, options, narrow_band_vox, source);
  std::int64_t next_k = 0;
  const SlabSink sink = [&](std::int64_t k0, const Volume& slab) {
    const auto& s = slab.geometry().size;
    if (k0 != next_k || s[0] != geometry.size[0] || s[1] != geometry.size[1] || k0 + s[2] > geometry.size[2])
      throw Error(ErrorCode::Internal, source + ": slab at k = " + std::to_string(k0) + " does not continue the image");
    slab.visit([&](const auto& v) {
      for (std::int64_t k = 0; k < s[2]; ++k) builder.add(v.data() + k * s[0] * s[1]);
    });
    next_k = k0 + s[2];
  };
  produce(sink);
  return builder.finish(geometry);
}

std::unique_ptr<Oracle> make_sparse_grey_oracle(const Volume& volume, const GreyOracleOptions& options, const std::string& source,
                                                int narrow_band_vox) {
  return build_sparse_grey_oracle(volume.geometry(), [&](const SlabSink& sink) { sink(0, volume); }, options, source, narrow_band_vox);
}

std::unique_ptr<Oracle> build_sparse_label_oracle(const ImageGeometry& geometry, const std::function<void(const SlabSink&)>& produce,
                                                  const LabelOracleOptions& options, const std::string& source) {
  initialize_openvdb();
  geometry.validate(source);
  auto grid = openvdb::Int32Grid::create(0);
  auto accessor = grid->getAccessor();
  std::int64_t next_k = 0;
  const SlabSink sink = [&](std::int64_t k0, const Volume& slab) {
    const auto& s = slab.geometry().size;
    if (k0 != next_k || s[0] != geometry.size[0] || s[1] != geometry.size[1] || k0 + s[2] > geometry.size[2])
      throw Error(ErrorCode::Internal, source + ": slab at k = " + std::to_string(k0) + " does not continue the image");
    if (!is_integer(slab.type())) throw Error(ErrorCode::InvalidArgument, source + ": a " + std::string(to_string(slab.type())) + " image is not a label map");
    slab.visit([&](const auto& v) {
      std::size_t n = 0;
      for (std::int64_t k = 0; k < s[2]; ++k)
        for (std::int64_t j = 0; j < s[1]; ++j)
          for (std::int64_t i = 0; i < s[0]; ++i, ++n)
            if (v[n] != 0)
              accessor.setValue(Coord(static_cast<int>(i), static_cast<int>(j), static_cast<int>(k0 + k)), static_cast<std::int32_t>(v[n]));
    });
    // Prune as we go so uniform interiors collapse to tiles before the next slab arrives.
    openvdb::tools::prune(grid->tree());
    next_k = k0 + s[2];
  };
  produce(sink);
  if (next_k != geometry.size[2]) throw Error(ErrorCode::Internal, source + ": slabs ended at k = " + std::to_string(next_k));
  grid->setTransform(transform_of(geometry));
  return label_oracle_from_grid(grid, geometry, Coord(0, 0, 0), options, source);
}

std::unique_ptr<Oracle> make_sparse_label_oracle(const Volume& volume, const LabelOracleOptions& options, const std::string& source) {
  check_label_map(volume, source);
  return build_sparse_label_oracle(volume.geometry(), [&](const SlabSink& sink) { sink(0, volume); }, options, source);
}

namespace {

// The grid read_vdb_oracle and the others pick in a .vdb file: `grid_name`, or the first one. With
// `metadata_only`, the grid's metadata and transform without its tree. Throws NoInput for a missing file,
// BadData for an unreadable file or a missing grid. The file is checked first (vdb_check.hpp): OpenVDB
// reads only what the check walked.
openvdb::GridBase::Ptr read_grid(const std::filesystem::path& path, const std::string& grid_name, bool metadata_only) {
  initialize_openvdb();
  const std::string source = path.string();
  check_input_file(path);
  const detail::VdbLayout layout = detail::check_vdb_layout(path);
  const detail::VdbGridEntry& grid = detail::pick_vdb_grid(layout, grid_name, source);
  detail::check_vdb_grid(path, layout, grid, !metadata_only);
  try {
    openvdb::io::File file(source);
    // No delayed loading: it would copy the file to a temporary (left behind by a run that ends without
    // destroying the grid) and map it, and read the leaves later, outside this function's error handling.
    file.open(false);
    openvdb::GridBase::Ptr base = metadata_only ? file.readGridMetadata(grid.name) : file.readGrid(grid.name);
    file.close();
    return base;
  } catch (const openvdb::Exception& e) {
    throw Error(ErrorCode::BadData, source + ": cannot read OpenVDB file: " + one_line(e.what()));
  }
}

// The box of a read grid's active voxels; BadData if it has none.
CoordBBox active_box(const openvdb::GridBase& base, const std::string& source) {
  const CoordBBox active = base.evalActiveVoxelBoundingBox();
  if (active.empty()) throw Error(ErrorCode::BadData, source + ": grid \"" + base.getName() + "\" has no active voxel");
  return active;
}

// The range of a float grid's stored values and its background (what lies beyond them). A NaN or an
// infinity is refused, as the dense readers refuse them (damage inside a compressed leaf reads as any value).
std::pair<float, float> value_range(const openvdb::FloatGrid& grid, const std::string& source) {
  float min = grid.background(), max = grid.background();
  std::uint64_t non_finite = !std::isfinite(grid.background());
  for (auto it = grid.cbeginValueOn(); it; ++it) {
    non_finite += !std::isfinite(*it);
    min = std::min(min, *it);
    max = std::max(max, *it);
  }
  if (non_finite) throw Error(ErrorCode::BadData, source + ": " + std::to_string(non_finite) + " grid values are NaN or infinite");
  return {min, max};
}

[[noreturn]] void unsupported_grid(const openvdb::GridBase& base, const std::string& source) {
  throw Error(ErrorCode::BadData, source + ": grid \"" + base.getName() + "\" is of type " + base.type() + "; volmesh reads float and int32 grids");
}

}  // namespace

std::unique_ptr<Oracle> read_vdb_oracle(const std::filesystem::path& path, const std::string& grid_name, const GreyOracleOptions& grey,
                                        const LabelOracleOptions& labels, ImageGeometry* geometry_out) {
  const std::string source = path.string();
  const openvdb::GridBase::Ptr base = read_grid(path, grid_name, false);
  const CoordBBox active = active_box(*base, source);
  const Coord offset = active.min();
  const ImageGeometry geometry = geometry_of(base->transform(), offset, active.dim(), source);
  if (geometry_out) *geometry_out = geometry;
  if (auto floats = openvdb::gridPtrCast<openvdb::FloatGrid>(base)) {
    const auto [min, max] = value_range(*floats, source);
    // The background is what lies beyond the stored voxels: it must be outside the object.
    GreyOracleOptions with_background = grey;
    with_background.outside_value = floats->background();
    resolve_outside_value(min, max, with_background, source);
    return std::make_unique<SparseGreyOracle>(floats, geometry, offset, with_background);
  }
  if (auto ints = openvdb::gridPtrCast<openvdb::Int32Grid>(base)) {
    if (ints->background() != 0) throw Error(ErrorCode::BadData, source + ": label grid background is " + std::to_string(ints->background()) + ", must be 0");
    return label_oracle_from_grid(ints, geometry, offset, labels, source);
  }
  unsupported_grid(*base, source);
}

VolumeSummary summarize_vdb(const std::filesystem::path& path, const std::string& grid_name) {
  const std::string source = path.string();
  const openvdb::GridBase::Ptr base = read_grid(path, grid_name, false);
  const CoordBBox active = active_box(*base, source);
  VolumeSummary summary;
  summary.geometry = geometry_of(base->transform(), active.min(), active.dim(), source);
  if (auto floats = openvdb::gridPtrCast<openvdb::FloatGrid>(base)) {
    summary.type = ScalarType::Float32;
    std::tie(summary.min, summary.max) = value_range(*floats, source);
    return summary;
  }
  if (auto ints = openvdb::gridPtrCast<openvdb::Int32Grid>(base)) {
    summary.type = ScalarType::Int32;
    summary.is_label_map = true;
    std::map<std::int64_t, std::int64_t> counts;
    std::int64_t stored = 0;
    for (auto it = ints->cbeginValueOn(); it; ++it) {
      const auto n = static_cast<std::int64_t>(it.getVoxelCount());
      counts[*it] += n;
      stored += n;
    }
    const auto box_voxels = static_cast<std::int64_t>(active.volume());
    if (box_voxels > stored) counts[ints->background()] += box_voxels - stored;
    summary.min = static_cast<double>(counts.begin()->first);
    summary.max = static_cast<double>(counts.rbegin()->first);
    for (const auto& [value, voxels] : counts) summary.labels.push_back({value, voxels, value == 0 ? 0 : -1});
    return summary;
  }
  unsupported_grid(*base, source);
}

bool vdb_grid_is_grey(const std::filesystem::path& path, const std::string& grid_name) {
  return read_grid(path, grid_name, true)->type() == openvdb::FloatGrid::gridType();
}

void write_vdb(const Volume& volume, const std::filesystem::path& path, const std::string& grid_name) {
  initialize_openvdb();
  const std::string target = path.string();
  const ImageGeometry& g = volume.geometry();
  openvdb::GridBase::Ptr base;
  const auto fill = [&](auto grid) {
    using Value = typename decltype(grid)::element_type::ValueType;
    auto accessor = grid->getAccessor();
    const Value background = grid->background();
    volume.visit([&](const auto& v) {
      std::size_t n = 0;
      for (std::int64_t k = 0; k < g.size[2]; ++k)
        for (std::int64_t j = 0; j < g.size[1]; ++j)
          for (std::int64_t i = 0; i < g.size[0]; ++i, ++n)
            if (static_cast<Value>(v[n]) != background)
              accessor.setValue(Coord(static_cast<int>(i), static_cast<int>(j), static_cast<int>(k)), static_cast<Value>(v[n]));
    });
    openvdb::tools::prune(grid->tree());
    grid->setTransform(transform_of(g));
    grid->setName(grid_name);
    base = grid;
  };
  if (is_integer(volume.type()))
    fill(openvdb::Int32Grid::create(0));
  else
    fill(openvdb::FloatGrid::create(static_cast<float>(summarize(volume, VoxelMeaning::Grey).min)));
  AtomicOutput out(path);
  try {
    openvdb::io::File file(out.temporary().string());
    file.write({base});
    file.close();
  } catch (const openvdb::Exception& e) {
    throw Error(ErrorCode::CannotCreateOutput, target + ": cannot write OpenVDB file: " + one_line(e.what()));
  }
  // io::File::write never looks at its stream after writing: a full disk or a file size limit leaves a short
  // file and no error. The file is checked as it will be read.
  try {
    const detail::VdbLayout layout = detail::check_vdb_layout(out.temporary());
    detail::check_vdb_grid(out.temporary(), layout, detail::pick_vdb_grid(layout, grid_name, target), true);
  } catch (const Error&) {
    throw Error(ErrorCode::CannotCreateOutput, target + ": write failed (disk full?): the written file does not read back");
  }
  out.commit();
}

}  // namespace volmesh
