// Crop and pad are plain index arithmetic; smoothing, resampling and connected components use ITK.
#include "volmesh/image/filters.hpp"

#include <itkImage.h>
#include <itkImportImageFilter.h>
#include <itkLinearInterpolateImageFunction.h>
#include <itkNearestNeighborInterpolateImageFunction.h>
#include <itkResampleImageFilter.h>
#include <itkSmoothingRecursiveGaussianImageFilter.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>
#include <string>

#include "itk_message.hpp"
#include "volmesh/core/error.hpp"
#include "volmesh/core/union_find.hpp"

namespace volmesh {

using detail::itk_message;

namespace {

// A view of our voxels as an ITK image, without copying (the Volume keeps ownership).
template <class T>
typename itk::Image<T, 3>::Pointer as_itk(const Volume& volume, const T* voxels) {
  using Import = itk::ImportImageFilter<T, 3>;
  const ImageGeometry& g = volume.geometry();
  auto import = Import::New();
  typename Import::RegionType region;
  typename Import::OriginType origin;
  typename Import::SpacingType spacing;
  typename Import::DirectionType direction;
  for (unsigned a = 0; a < 3; ++a) {
    region.SetSize(a, static_cast<itk::SizeValueType>(g.size[a]));
    origin[a] = g.origin_mm[static_cast<int>(a)];
    spacing[a] = g.spacing_mm[static_cast<int>(a)];
    for (unsigned r = 0; r < 3; ++r) direction[r][a] = g.direction.m[r][a];
  }
  import->SetRegion(region);
  import->SetOrigin(origin);
  import->SetSpacing(spacing);
  import->SetDirection(direction);
  import->SetImportPointer(const_cast<T*>(voxels), static_cast<itk::SizeValueType>(g.voxel_count()), false);
  import->Update();
  return import->GetOutput();
}

template <class T>
Volume from_itk(const itk::Image<T, 3>& image) {
  ImageGeometry g;
  const auto size = image.GetLargestPossibleRegion().GetSize();
  for (unsigned a = 0; a < 3; ++a) {
    g.size[a] = static_cast<std::int64_t>(size[a]);
    g.origin_mm[static_cast<int>(a)] = image.GetOrigin()[a];
    g.spacing_mm[static_cast<int>(a)] = image.GetSpacing()[a];
    for (unsigned r = 0; r < 3; ++r) g.direction.m[r][a] = image.GetDirection()[r][a];
  }
  const T* p = image.GetBufferPointer();
  return Volume(g, std::vector<T>(p, p + g.voxel_count()));
}

template <class T>
T cast_value(double value) {
  return static_cast<T>(value);
}

}  // namespace

IndexBox object_box(const Volume& volume, double threshold, bool above) {
  const auto& size = volume.geometry().size;
  IndexBox box{{size[0], size[1], size[2]}, {0, 0, 0}};
  volume.visit([&](const auto& voxels) {
    std::size_t n = 0;
    for (std::int64_t k = 0; k < size[2]; ++k)
      for (std::int64_t j = 0; j < size[1]; ++j)
        for (std::int64_t i = 0; i < size[0]; ++i, ++n) {
          const double v = static_cast<double>(voxels[n]);
          if (above ? !(v > threshold) : !(v < threshold)) continue;
          const std::int64_t index[3] = {i, j, k};
          for (int a = 0; a < 3; ++a) {
            box.lo[a] = std::min(box.lo[a], index[a]);
            box.hi[a] = std::max(box.hi[a], index[a] + 1);
          }
        }
  });
  return box;
}

namespace {

// Copies the voxels of the (possibly out-of-image) box `box` into a new volume, `fill` where outside.
Volume extract(const Volume& volume, const IndexBox& box, double fill) {
  const ImageGeometry& g = volume.geometry();
  ImageGeometry out = g;
  for (int a = 0; a < 3; ++a) out.size[a] = box.hi[a] - box.lo[a];
  out.origin_mm = g.index_to_world({static_cast<double>(box.lo[0]), static_cast<double>(box.lo[1]),
                                    static_cast<double>(box.lo[2])});
  Volume result(out, volume.type());
  std::visit(
      [&](auto& dst) {
        using T = typename std::decay_t<decltype(dst)>::value_type;
        const auto& src = std::get<VoxelBuffer<T>>(volume.storage());
        std::fill(dst.begin(), dst.end(), cast_value<T>(fill));
        for (std::int64_t k = std::max<std::int64_t>(box.lo[2], 0); k < std::min(box.hi[2], g.size[2]); ++k)
          for (std::int64_t j = std::max<std::int64_t>(box.lo[1], 0); j < std::min(box.hi[1], g.size[1]); ++j) {
            const std::int64_t i0 = std::max<std::int64_t>(box.lo[0], 0), i1 = std::min(box.hi[0], g.size[0]);
            if (i0 >= i1) continue;
            const auto from = src.begin() + volume.linear_index(i0, j, k);
            const auto to = dst.begin() + result.linear_index(i0 - box.lo[0], j - box.lo[1], k - box.lo[2]);
            std::copy(from, from + (i1 - i0), to);
          }
      },
      result.storage());
  return result;
}

}  // namespace

Volume crop(const Volume& volume, const IndexBox& box) {
  IndexBox clipped = box;
  for (int a = 0; a < 3; ++a) {
    clipped.lo[a] = std::max<std::int64_t>(box.lo[a], 0);
    clipped.hi[a] = std::min(box.hi[a], volume.geometry().size[a]);
  }
  if (clipped.empty()) throw Error(ErrorCode::InvalidArgument, "crop: the box does not overlap the image");
  return extract(volume, clipped, 0);
}

Volume pad(const Volume& volume, std::int64_t margin_vox, double value) {
  if (margin_vox < 0) throw Error(ErrorCode::InvalidArgument, "pad: margin " + std::to_string(margin_vox) + " voxels is negative");
  const auto& size = volume.geometry().size;
  return extract(volume, {{-margin_vox, -margin_vox, -margin_vox}, {size[0] + margin_vox, size[1] + margin_vox, size[2] + margin_vox}}, value);
}

Volume crop_to_object(const Volume& volume, double threshold, bool above, std::int64_t margin_vox, double outside_value) {
  IndexBox box = object_box(volume, threshold, above);
  if (box.empty())
    throw Error(ErrorCode::BadData, std::string("crop_to_object: no voxel is ") + (above ? "above " : "below ") + std::to_string(threshold));
  for (int a = 0; a < 3; ++a) {
    box.lo[a] -= margin_vox;
    box.hi[a] += margin_vox;
  }
  return extract(volume, box, outside_value);
}

Volume gaussian_smooth(const Volume& volume, double sigma_mm) {
  if (!(sigma_mm > 0) || !std::isfinite(sigma_mm))
    throw Error(ErrorCode::InvalidArgument, "smoothing sigma " + std::to_string(sigma_mm) + " mm must be positive");
  std::vector<float> values(static_cast<std::size_t>(volume.voxel_count()));
  volume.visit([&](const auto& voxels) { std::transform(voxels.begin(), voxels.end(), values.begin(), [](auto v) { return static_cast<float>(v); }); });
  using Image = itk::Image<float, 3>;
  auto filter = itk::SmoothingRecursiveGaussianImageFilter<Image, Image>::New();
  filter->SetInput(as_itk(volume, values.data()));
  filter->SetSigma(sigma_mm);
  try {
    filter->Update();
  } catch (const itk::ExceptionObject& e) {
    throw Error(ErrorCode::Internal, "gaussian smoothing failed: " + itk_message(e));
  }
  return from_itk(*filter->GetOutput());
}

Volume resample(const Volume& volume, Vec3 spacing_mm, Interpolation interpolation) {
  for (int a = 0; a < 3; ++a)
    if (!(spacing_mm[a] > 0) || !std::isfinite(spacing_mm[a]))
      throw Error(ErrorCode::InvalidArgument, "resample: spacing " + to_string(spacing_mm) + " mm must be positive");
  const ImageGeometry& g = volume.geometry();
  return volume.visit([&](const auto& voxels) {
    using T = typename std::decay_t<decltype(voxels)>::value_type;
    using Image = itk::Image<T, 3>;
    auto filter = itk::ResampleImageFilter<Image, Image>::New();
    filter->SetInput(as_itk(volume, voxels.data()));
    if (interpolation == Interpolation::Nearest)
      filter->SetInterpolator(itk::NearestNeighborInterpolateImageFunction<Image, double>::New());
    else
      filter->SetInterpolator(itk::LinearInterpolateImageFunction<Image, double>::New());
    typename Image::SizeType size;
    typename Image::SpacingType spacing;
    for (unsigned a = 0; a < 3; ++a) {
      // Same physical extent (first to last voxel centre), rounded down to whole new voxels.
      const double extent = (static_cast<double>(g.size[a]) - 1) * g.spacing_mm[static_cast<int>(a)];
      size[a] = static_cast<itk::SizeValueType>(std::floor(extent / spacing_mm[static_cast<int>(a)] + 1e-9)) + 1;
      spacing[a] = spacing_mm[static_cast<int>(a)];
    }
    filter->SetSize(size);
    filter->SetOutputSpacing(spacing);
    filter->SetOutputOrigin(filter->GetInput()->GetOrigin());
    filter->SetOutputDirection(filter->GetInput()->GetDirection());
    try {
      filter->Update();
    } catch (const itk::ExceptionObject& e) {
      throw Error(ErrorCode::Internal, "resampling failed: " + itk_message(e));
    }
    return from_itk(*filter->GetOutput());
  });
}

namespace {

// Run-length labelling. Each row (fixed j, k) is cut into runs of equal value; a run is joined to the runs
// of equal value that touch it in the rows already seen: (j-1, k) and (j, k-1) for face connectivity, and
// also (j-1, k-1), (j+1, k-1) for 26-connectivity, where runs touch when their x ranges overlap
// or (26) meet at a corner. Work and memory go with the number of runs, not voxels: label maps have few.
// Components are numbered 1..N in scan order of their first voxel; count_per_value gets the number of
// components of each non-zero value.
template <typename T>
ComponentRuns label_runs(const Volume& volume, const VoxelBuffer<T>& voxels, bool full, std::map<std::int64_t, int>& count_per_value) {
  const auto& size = volume.geometry().size;
  const std::int64_t nx = size[0], ny = size[1], nz = size[2];
  if (nx >= std::numeric_limits<std::int32_t>::max())
    throw Error(ErrorCode::InvalidArgument, "connected components: rows of " + std::to_string(nx) + " voxels are too long");
  ComponentRuns result;
  auto& runs = result.runs;
  auto& row_begin = result.row_begin;
  row_begin.assign(static_cast<std::size_t>(ny * nz) + 1, 0);
  for (std::int64_t row = 0; row < ny * nz; ++row) {
    row_begin[static_cast<std::size_t>(row)] = runs.size();
    const T* line = voxels.data() + row * nx;
    for (std::int64_t x = 0; x < nx;) {
      std::int64_t end = x + 1;
      while (end < nx && line[end] == line[x]) ++end;
      runs.push_back({static_cast<std::int32_t>(x), static_cast<std::int32_t>(end), 0});
      x = end;
    }
  }
  row_begin.back() = runs.size();
  if (runs.size() >= std::numeric_limits<std::uint32_t>::max())
    throw Error(ErrorCode::InvalidArgument, "connected components: too many runs (" + std::to_string(runs.size()) + ")");
  const auto value = [&](std::int64_t row, std::size_t r) { return voxels[static_cast<std::size_t>(row * nx + runs[r].x0)]; };

  SmallestRootSets sets(runs.size());
  const std::int64_t reach = full ? 1 : 0;  // how far past its end a run touches a run of a neighbouring row
  const auto join_rows = [&](std::int64_t row, std::int64_t other) {
    std::size_t a = row_begin[static_cast<std::size_t>(row)], b = row_begin[static_cast<std::size_t>(other)];
    const std::size_t a_end = row_begin[static_cast<std::size_t>(row) + 1], b_end = row_begin[static_cast<std::size_t>(other) + 1];
    for (; a < a_end; ++a) {
      // Skip the runs wholly left of run a's reach; they are left of every later run of this row too.
      while (b < b_end && runs[b].x1 + reach <= runs[a].x0) ++b;
      for (std::size_t c = b; c < b_end && runs[c].x0 < runs[a].x1 + reach; ++c)
        if (value(other, c) == value(row, a)) sets.unite(static_cast<std::uint32_t>(a), static_cast<std::uint32_t>(c));
    }
  };
  for (std::int64_t k = 0; k < nz; ++k)
    for (std::int64_t j = 0; j < ny; ++j) {
      const std::int64_t row = j + ny * k;
      if (j > 0) join_rows(row, row - 1);
      if (k > 0) join_rows(row, row - ny);
      if (full && k > 0 && j > 0) join_rows(row, row - ny - 1);
      if (full && k > 0 && j + 1 < ny) join_rows(row, row - ny + 1);
    }

  // The roots are the smallest runs of their sets, so numbering runs in order numbers the components in
  // scan order of their first voxel.
  std::uint32_t next = 0;
  for (std::int64_t row = 0; row < ny * nz; ++row)
    for (std::size_t r = row_begin[static_cast<std::size_t>(row)]; r < row_begin[static_cast<std::size_t>(row) + 1]; ++r) {
      const std::uint32_t root = sets.root(static_cast<std::uint32_t>(r));
      if (root == r) {
        runs[r].component = ++next;
        // Value 0 is the background of a label map: not counted.
        if (value(row, r) != 0) ++count_per_value[static_cast<std::int64_t>(value(row, r))];
      } else {
        runs[r].component = runs[root].component;
      }
    }
  result.count = next;
  return result;
}

ComponentRuns runs_of(const Volume& volume, bool full, std::map<std::int64_t, int>& count_per_value) {
  if (!is_integer(volume.type()))
    throw Error(ErrorCode::InvalidArgument, "connected components need an integer (label) image, not " + std::string(to_string(volume.type())));
  return volume.visit([&](const auto& voxels) -> ComponentRuns {
    using T = typename std::decay_t<decltype(voxels)>::value_type;
    if constexpr (std::is_floating_point_v<T>) {
      throw Error(ErrorCode::Internal, "unreachable");
    } else {
      return label_runs(volume, voxels, full, count_per_value);
    }
  });
}

}  // namespace

Components connected_components(const Volume& volume, bool full) {
  Components result;
  const ComponentRuns runs = runs_of(volume, full, result.count_per_value);
  result.ids = Volume(volume.geometry(), ScalarType::UInt32);
  auto& ids = std::get<VoxelBuffer<std::uint32_t>>(result.ids.storage());
  const std::int64_t nx = volume.geometry().size[0];
  for (std::size_t row = 0; row + 1 < runs.row_begin.size(); ++row)
    for (std::size_t r = runs.row_begin[row]; r < runs.row_begin[row + 1]; ++r)
      std::fill(ids.begin() + static_cast<std::int64_t>(row) * nx + runs.runs[r].x0, ids.begin() + static_cast<std::int64_t>(row) * nx + runs.runs[r].x1,
                runs.runs[r].component);
  return result;
}

std::map<std::int64_t, int> component_counts(const Volume& volume, bool full) {
  std::map<std::int64_t, int> counts;
  runs_of(volume, full, counts);
  return counts;
}

ComponentRuns component_runs(const Volume& volume, bool full) {
  std::map<std::int64_t, int> counts;
  return runs_of(volume, full, counts);
}


std::map<std::int64_t, DroppedComponents> drop_small_components(Volume& volume, std::int64_t min_voxels) {
  std::map<std::int64_t, DroppedComponents> dropped;
  if (min_voxels <= 1) return dropped;
  const Components components = connected_components(volume);
  const auto& ids = std::get<VoxelBuffer<std::uint32_t>>(components.ids.storage());
  std::vector<std::int64_t> size;
  for (const std::uint32_t id : ids) {
    if (id >= size.size()) size.resize(id + 1, 0);
    ++size[id];
  }
  const auto& dims = volume.geometry().size;
  const std::int64_t stride[3] = {1, dims[0], dims[0] * dims[1]};
  std::visit(
      [&](auto& voxels) {
        using T = typename std::decay_t<decltype(voxels)>::value_type;
        // Votes of each small component's outside face neighbours, from the original values.
        std::map<std::uint32_t, std::map<T, std::int64_t>> votes;
        std::map<std::uint32_t, T> value_of;
        for (std::int64_t k = 0; k < dims[2]; ++k)
          for (std::int64_t j = 0; j < dims[1]; ++j)
            for (std::int64_t i = 0; i < dims[0]; ++i) {
              const std::int64_t n = volume.linear_index(i, j, k);
              const std::uint32_t id = ids[static_cast<std::size_t>(n)];
              if (voxels[static_cast<std::size_t>(n)] == 0 || size[id] >= min_voxels) continue;
              value_of[id] = voxels[static_cast<std::size_t>(n)];
              const std::int64_t at[3] = {i, j, k};
              for (int a = 0; a < 3; ++a)
                for (const int step : {-1, 1}) {
                  if (at[a] + step < 0 || at[a] + step >= dims[a]) continue;
                  const std::int64_t m = n + step * stride[a];
                  if (ids[static_cast<std::size_t>(m)] != id) ++votes[id][voxels[static_cast<std::size_t>(m)]];
                }
            }
        std::vector<T> new_value(size.size(), 0);
        std::vector<bool> dropping(size.size(), false);
        for (const auto& [id, value] : value_of) {
          T best = 0;
          std::int64_t most = -1;
          for (const auto& [v, count] : votes[id])  // increasing values: ties keep the smaller
            if (count > most) {
              most = count;
              best = v;
            }
          new_value[id] = best;
          dropping[id] = true;
          DroppedComponents& d = dropped[static_cast<std::int64_t>(value)];
          ++d.components;
          d.voxels += size[id];
        }
        for (std::size_t n = 0; n < voxels.size(); ++n)
          if (dropping[ids[n]]) voxels[n] = new_value[ids[n]];
      },
      volume.storage());
  return dropped;
}

}  // namespace volmesh
