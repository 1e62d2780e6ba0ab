// Crop and pad are plain index arithmetic; smoothing, resampling and connected components use ITK.
#include "volmesh/image/filters.hpp"

#include <itkImage.h>
#include <itkImportImageFilter.h>
#include <itkLinearInterpolateImageFunction.h>
#include <itkNearestNeighborInterpolateImageFunction.h>
#include <itkResampleImageFilter.h>
#include <itkScalarConnectedComponentImageFilter.h>
#include <itkSmoothingRecursiveGaussianImageFilter.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "itk_message.hpp"
#include "volmesh/core/error.hpp"

namespace volmesh {

using detail::itk_message;

namespace {

// A view of our voxels as an ITK image, without copying (the Volume keeps ownership).
template <class T>
typename itk::Image<T, 3>::Pointer as_itk(const Volume& volume, const std::vector<T>& voxels) {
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
  import->SetImportPointer(const_cast<T*>(voxels.data()), voxels.size(), false);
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
        const auto& src = std::get<std::vector<T>>(volume.storage());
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
  filter->SetInput(as_itk(volume, values));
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
    filter->SetInput(as_itk(volume, voxels));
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

Components connected_components(const Volume& volume, bool full) {
  if (!is_integer(volume.type()))
    throw Error(ErrorCode::InvalidArgument, "connected components need an integer (label) image, not " + std::string(to_string(volume.type())));
  return volume.visit([&](const auto& voxels) -> Components {
    using T = typename std::decay_t<decltype(voxels)>::value_type;
    if constexpr (std::is_floating_point_v<T>) {
      throw Error(ErrorCode::Internal, "unreachable");
    } else {
      using Image = itk::Image<T, 3>;
      using Ids = itk::Image<std::uint32_t, 3>;
      auto filter = itk::ScalarConnectedComponentImageFilter<Image, Ids>::New();
      filter->SetInput(as_itk(volume, voxels));
      filter->SetDistanceThreshold(0);  // a component is a connected set of voxels of one value
      filter->SetFullyConnected(full);
      try {
        filter->Update();
      } catch (const itk::ExceptionObject& e) {
        throw Error(ErrorCode::Internal, "connected components failed: " + itk_message(e));
      }
      Components result{from_itk(*filter->GetOutput()), {}};
      const auto& ids = std::get<std::vector<std::uint32_t>>(result.ids.storage());
      // ITK numbers components 1..N consecutively. Value 0 is the background of a label map: not counted.
      const std::uint32_t max_id = ids.empty() ? 0 : *std::max_element(ids.begin(), ids.end());
      std::vector<bool> seen(static_cast<std::size_t>(max_id) + 1, false);
      for (std::size_t n = 0; n < ids.size(); ++n)
        if (voxels[n] != 0 && !seen[ids[n]]) {
          seen[ids[n]] = true;
          ++result.count_per_value[static_cast<std::int64_t>(voxels[n])];
        }
      return result;
    }
  });
}

}  // namespace volmesh
