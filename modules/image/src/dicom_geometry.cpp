#include "dicom_geometry.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numeric>

#include "volmesh/core/error.hpp"
#include "volmesh/image/volume.hpp"

namespace volmesh::detail {

namespace {

// An orientation is two unit vectors at right angles to the tolerance ImageGeometry::validate applies
// (what DICOM's 6-digit cosines need); the same tolerance says two slices share one orientation.
constexpr double kCosineTolerance = 1e-4;
// A slice is where the regular grid puts it to 1% of the slice distance along the normal (the figure of
// the issue), and to 5% of a pixel across (positions are often stored with 2 decimals: 0.005 mm per
// coordinate, which 1% of a 0.5 mm pixel would call a tilt).
constexpr double kAlongTolerance = 0.01, kAcrossTolerance = 0.05;

std::string mm(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.6g", value);
  return text;
}

std::vector<double> numbers(const std::string& text, std::size_t count, const std::string& file, const char* tag) {
  std::vector<double> values;
  const char* p = text.c_str();
  while (*p) {
    char* end = nullptr;
    const double v = std::strtod(p, &end);
    if (end == p || !std::isfinite(v)) break;
    values.push_back(v);
    while (*end == ' ') ++end;
    if (*end == '\0') {
      p = end;
      break;
    }
    if (*end != '\\') break;
    p = end + 1;
  }
  if (text.empty()) throw Error(ErrorCode::BadData, file + ": no " + tag + "; the slice cannot be placed in the patient");
  if (*p != '\0' || values.size() != count)
    throw Error(ErrorCode::BadData, file + ": " + tag + " \"" + text + "\" is not " + std::to_string(count) + " finite numbers");
  return values;
}

bool same_cosines(const std::vector<double>& a, const std::vector<double>& b) {
  for (std::size_t i = 0; i < a.size(); ++i)
    if (std::abs(a[i] - b[i]) > kCosineTolerance) return false;
  return true;
}

// The first irregularity of a stack whose positions along the normal (sorted) or across it are off the
// regular grid: a missing slice where one distance is a whole multiple of the usual one, else the distance
// that differs most, else the in-plane drift of a gantry tilt.
std::string irregularity(bool off_along, const std::vector<double>& along, const std::vector<std::string>& files,
                         const std::vector<double>& across, double median_gap) {
  const std::size_t n = along.size();
  if (off_along) {
    std::size_t worst = 0;
    for (std::size_t k = 0; k + 1 < n; ++k)
      if (std::abs(along[k + 1] - along[k] - median_gap) > std::abs(along[worst + 1] - along[worst] - median_gap)) worst = k;
    const double gap = along[worst + 1] - along[worst], ratio = gap / median_gap;
    const double whole = std::round(ratio);
    const std::string where = files[worst] + " (" + mm(along[worst]) + " mm) and " + files[worst + 1] + " (" + mm(along[worst + 1]) + " mm)";
    if (whole >= 2 && std::abs(ratio - whole) < 0.05)
      return std::to_string(static_cast<long>(whole) - 1) + (whole == 2 ? " slice" : " slices") + " missing between " + where +
             " along the slice normal: the series' slices are " + mm(median_gap) + " mm apart";
    return "uneven slice spacing: " + mm(gap) + " mm between " + where + " along the slice normal, " + mm(median_gap) + " mm elsewhere";
  }
  std::size_t worst = 0;
  for (std::size_t k = 1; k < n; ++k)
    if (across[k] > across[worst]) worst = k;
  const double tilt_deg = std::atan2(across[worst], along[worst] - along.front()) * 180 / kPi;
  return "slices sheared against their orientation (gantry tilt " + mm(tilt_deg) + " deg): " + files[worst] + " is " + mm(across[worst]) +
         " mm off the stack's axis across the slices";
}

}  // namespace

DicomStack dicom_stack(const std::vector<DicomSliceTags>& slices, std::int64_t columns, std::int64_t rows, const std::string& source) {
  if (slices.empty()) throw Error(ErrorCode::BadData, source + ": series has no slice");
  DicomStack stack;
  stack.columns = columns;
  stack.rows = rows;
  const std::size_t n = slices.size();

  std::vector<Vec3> positions(n);
  std::vector<double> first_cosines, first_spacing;
  for (std::size_t i = 0; i < n; ++i) {
    const DicomSliceTags& s = slices[i];
    const std::vector<double> p = numbers(s.position, 3, s.file, "ImagePositionPatient (0020,0032)");
    const std::vector<double> o = numbers(s.orientation, 6, s.file, "ImageOrientationPatient (0020,0037)");
    const std::vector<double> d = numbers(s.pixel_spacing, 2, s.file, "PixelSpacing (0028,0030)");
    positions[i] = {p[0], p[1], p[2]};
    if (!(d[0] > 0 && d[1] > 0))
      throw Error(ErrorCode::BadData, s.file + ": PixelSpacing (0028,0030) \"" + s.pixel_spacing + "\" must be two distances > 0 mm");
    if (i == 0) {
      const Vec3 r{o[0], o[1], o[2]}, c{o[3], o[4], o[5]};
      if (std::abs(norm(r) - 1) > kCosineTolerance || std::abs(norm(c) - 1) > kCosineTolerance || std::abs(dot(r, c)) > kCosineTolerance)
        throw Error(ErrorCode::BadData, s.file + ": ImageOrientationPatient (0020,0037) \"" + s.orientation +
                                            "\" is not two orthogonal unit vectors; the slice's axes are unknown");
      first_cosines = o;
      first_spacing = d;
      stack.row = r;
      stack.column = c;
      stack.normal = cross(r, c);
      stack.normal = (1 / norm(stack.normal)) * stack.normal;
      stack.row_step_mm = d[0];
      stack.column_step_mm = d[1];
      continue;
    }
    if (!same_cosines(o, first_cosines))
      throw Error(ErrorCode::BadData, s.file + ": ImageOrientationPatient (0020,0037) \"" + s.orientation + "\" differs from " +
                                          slices[0].file + "'s \"" + slices[0].orientation + "\": the orientation changes within the series");
    if (std::abs(d[0] - first_spacing[0]) > kCosineTolerance * first_spacing[0] || std::abs(d[1] - first_spacing[1]) > kCosineTolerance * first_spacing[1])
      throw Error(ErrorCode::BadData, s.file + ": PixelSpacing (0028,0030) \"" + s.pixel_spacing + "\" differs from " + slices[0].file +
                                          "'s \"" + slices[0].pixel_spacing + "\" within the series");
  }

  // Sorted along the normal; ties by file name keep the order independent of how the folder was listed.
  stack.order.resize(n);
  std::iota(stack.order.begin(), stack.order.end(), std::size_t{0});
  std::vector<double> along_unsorted(n);
  for (std::size_t i = 0; i < n; ++i) along_unsorted[i] = dot(positions[i], stack.normal);
  std::sort(stack.order.begin(), stack.order.end(), [&](std::size_t a, std::size_t b) {
    return along_unsorted[a] != along_unsorted[b] ? along_unsorted[a] < along_unsorted[b] : slices[a].file < slices[b].file;
  });
  std::vector<double> along(n), across(n);
  std::vector<std::string> files(n);
  for (std::size_t k = 0; k < n; ++k) {
    stack.positions_mm.push_back(positions[stack.order[k]]);
    along[k] = along_unsorted[stack.order[k]];
    files[k] = slices[stack.order[k]].file;
  }

  ImageGeometry& g = stack.grid;
  g.size = {columns, rows, static_cast<std::int64_t>(n)};
  g.spacing_mm = {stack.column_step_mm, stack.row_step_mm, 1};
  g.origin_mm = stack.positions_mm.front();
  for (int r = 0; r < 3; ++r) {
    g.direction.m[r][0] = stack.row[r];
    g.direction.m[r][1] = stack.column[r];
    g.direction.m[r][2] = stack.normal[r];
  }
  if (n == 1) return stack;

  const double extent = along.back() - along.front();
  const double pixel = std::min(stack.column_step_mm, stack.row_step_mm);
  if (extent < kAlongTolerance * pixel)
    throw Error(ErrorCode::BadData, source + ": all " + std::to_string(n) + " slices are at one position (" + mm(along.front()) +
                                        " mm along the slice normal); the series has no third dimension");
  std::vector<double> gaps(n - 1);
  for (std::size_t k = 0; k + 1 < n; ++k) gaps[k] = along[k + 1] - along[k];
  std::vector<double> sorted_gaps = gaps;
  std::nth_element(sorted_gaps.begin(), sorted_gaps.begin() + static_cast<std::ptrdiff_t>(sorted_gaps.size() / 2), sorted_gaps.end());
  const double median_gap = sorted_gaps[sorted_gaps.size() / 2];
  for (std::size_t k = 0; k + 1 < n; ++k)
    if (gaps[k] < kAlongTolerance * std::max(median_gap, pixel))
      throw Error(ErrorCode::BadData, source + ": " + files[k] + " and " + files[k + 1] + " are at the same position (" + mm(along[k]) +
                                          " mm along the slice normal): two slices of one place in the series (several acquisitions under one SeriesInstanceUID?)");

  bool off_across = false;
  for (std::size_t k = 0; k < n; ++k) {
    const Vec3 d = stack.positions_mm[k] - stack.positions_mm.front();
    const Vec3 in_plane = d - dot(d, stack.normal) * stack.normal;
    across[k] = norm(in_plane);
    if (across[k] > kAcrossTolerance * pixel) off_across = true;
  }
  const double regular = extent / static_cast<double>(n - 1);
  bool off_along = false;
  for (std::size_t k = 0; k < n; ++k)
    if (std::abs(along[k] - along.front() - static_cast<double>(k) * regular) > kAlongTolerance * regular) off_along = true;
  if (!off_along && !off_across) {
    g.spacing_mm.z = regular;
    return stack;
  }
  stack.irregular = irregularity(off_along, along, files, across, median_gap);

  // The orthogonal grid covering every slice: in-plane bounds of all slices in the (row, column) frame of
  // the first, the median distance across (uneven or missing slices are interpolated over).
  double lo_u = 0, hi_u = 0, lo_v = 0, hi_v = 0;
  for (const Vec3& p : stack.positions_mm) {
    const Vec3 d = p - stack.positions_mm.front();
    lo_u = std::min(lo_u, dot(d, stack.row));
    hi_u = std::max(hi_u, dot(d, stack.row));
    lo_v = std::min(lo_v, dot(d, stack.column));
    hi_v = std::max(hi_v, dot(d, stack.column));
  }
  const auto steps = [](double length, double step) { return static_cast<std::int64_t>(std::ceil(length / step - 1e-6)); };
  const std::int64_t layers = std::max<std::int64_t>(2, std::llround(extent / median_gap) + 1);
  g.size = {columns + steps(hi_u - lo_u, stack.column_step_mm), rows + steps(hi_v - lo_v, stack.row_step_mm), layers};
  g.spacing_mm.z = extent / static_cast<double>(layers - 1);
  g.origin_mm = stack.positions_mm.front() + lo_u * stack.row + lo_v * stack.column;
  return stack;
}

Volume resample_stack(const DicomStack& stack, const Volume& slices) {
  const std::int64_t columns = stack.columns, rows = stack.rows, plane = columns * rows;
  std::vector<float> pixels(static_cast<std::size_t>(slices.voxel_count()));
  slices.visit([&](const auto& v) { std::copy(v.begin(), v.end(), pixels.begin()); });
  const float background = pixels.empty() ? 0.0f : *std::min_element(pixels.begin(), pixels.end());
  const std::size_t n = stack.positions_mm.size();
  std::vector<double> along(n);
  for (std::size_t k = 0; k < n; ++k) along[k] = dot(stack.positions_mm[k], stack.normal);

  // Bilinear in slice k at world point p; the background outside the slice's pixel centres.
  const auto sample = [&](std::size_t k, Vec3 p) -> double {
    const Vec3 d = p - stack.positions_mm[k];
    const double u = dot(d, stack.row) / stack.column_step_mm, v = dot(d, stack.column) / stack.row_step_mm;
    constexpr double slack = 1e-6;
    if (u < -slack || v < -slack || u > static_cast<double>(columns - 1) + slack || v > static_cast<double>(rows - 1) + slack) return background;
    const auto i0 = std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor(u)), 0, std::max<std::int64_t>(columns - 2, 0));
    const auto j0 = std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor(v)), 0, std::max<std::int64_t>(rows - 2, 0));
    const std::int64_t i1 = std::min(i0 + 1, columns - 1), j1 = std::min(j0 + 1, rows - 1);
    const double fu = std::clamp(u - static_cast<double>(i0), 0.0, 1.0), fv = std::clamp(v - static_cast<double>(j0), 0.0, 1.0);
    const float* s = pixels.data() + static_cast<std::size_t>(k) * static_cast<std::size_t>(plane);
    const auto at = [&](std::int64_t i, std::int64_t j) { return static_cast<double>(s[j * columns + i]); };
    return (1 - fv) * ((1 - fu) * at(i0, j0) + fu * at(i1, j0)) + fv * ((1 - fu) * at(i0, j1) + fu * at(i1, j1));
  };

  const ImageGeometry& g = stack.grid;
  std::vector<float> out(static_cast<std::size_t>(g.voxel_count()));
  std::size_t next = 0;
  for (std::int64_t kz = 0; kz < g.size[2]; ++kz) {
    const double z = along.front() + static_cast<double>(kz) * g.spacing_mm.z;
    const std::size_t upper = std::min<std::size_t>(
        n - 1, std::max<std::size_t>(1, static_cast<std::size_t>(std::upper_bound(along.begin(), along.end(), z) - along.begin())));
    const std::size_t lower = upper - 1;
    const double w = std::clamp((z - along[lower]) / (along[upper] - along[lower]), 0.0, 1.0);
    for (std::int64_t j = 0; j < g.size[1]; ++j)
      for (std::int64_t i = 0; i < g.size[0]; ++i) {
        const Vec3 p = g.index_to_world({static_cast<double>(i), static_cast<double>(j), static_cast<double>(kz)});
        out[next++] = static_cast<float>((1 - w) * sample(lower, p) + w * sample(upper, p));
      }
  }
  return Volume(g, std::move(out));
}

}  // namespace volmesh::detail
