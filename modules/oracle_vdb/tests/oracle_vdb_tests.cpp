#include <gtest/gtest.h>
#include <openvdb/openvdb.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <random>
#include <set>

#include "../../oracle/tests/random_balls.hpp"
#include "volmesh/core/error.hpp"
#include "volmesh/image/filters.hpp"
#include "volmesh/image/io.hpp"
#include "volmesh/oracle/analytic.hpp"
#include "file_size_limit.hpp"
#include "volmesh/oracle_vdb/vdb_oracle.hpp"

namespace volmesh {
namespace {

namespace fs = std::filesystem;

const std::string kTestData = VOLMESH_TESTDATA_DIR;

// Dense and sparse oracles must agree exactly on labels and, to 1e-9, on crossings (issue 3).
void expect_agreement(const Oracle& dense, const Oracle& sparse, Vec3 sparse_shift, int samples, unsigned seed) {
  const Box3 box = dense.bounding_box();
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> ux(box.lo.x, box.hi.x), uy(box.lo.y, box.hi.y), uz(box.lo.z, box.hi.z), len(0.2, 1.0);
  std::normal_distribution<double> dir(0, 1);
  const double scale = norm(box.hi - box.lo);
  int crossings = 0;
  std::vector<Crossing> a, b;
  for (int n = 0; n < samples; ++n) {
    const Vec3 p{ux(rng), uy(rng), uz(rng)};
    ASSERT_EQ(dense.subdomain_at(p), sparse.subdomain_at(p - sparse_shift)) << to_string(p);
    Vec3 d{dir(rng), dir(rng), dir(rng)};
    d = (0.1 * scale * len(rng) / norm(d)) * d;
    a.clear();
    b.clear();
    dense.crossings(p, p + d, a);
    sparse.crossings(p - sparse_shift, p + d - sparse_shift, b);
    ASSERT_EQ(a.size(), b.size()) << to_string(p) << " + " << to_string(d);
    for (std::size_t i = 0; i < a.size(); ++i) {
      EXPECT_NEAR(a[i].t, b[i].t, 1e-9);
      EXPECT_EQ(a[i].before, b[i].before);
      EXPECT_EQ(a[i].after, b[i].after);
    }
    crossings += static_cast<int>(a.size());
    const Vec3 wa = dense.grid_to_world(p), wb = sparse.grid_to_world(p - sparse_shift);
    for (int c = 0; c < 3; ++c) ASSERT_NEAR(wa[c], wb[c], 1e-9);
  }
  EXPECT_GT(crossings, samples / 10) << "too few crossings for the comparison to mean much";
}

TEST(SparseOracle, SkullAgreesWithDense) {
  const Volume skull = read_volume(kTestData + "/skull_2.9.inr");
  GreyOracleOptions options;
  options.iso = 2.9;
  const GreyLevelOracle dense(skull, options, "skull");
  for (int band : {0, 1, 2}) {
    SCOPED_TRACE("narrow band " + std::to_string(band));
    const auto sparse = make_sparse_grey_oracle(skull, options, "skull", band);
    expect_agreement(dense, *sparse, {}, 4000, 1);
    EXPECT_EQ(sparse->labels(), dense.labels());
  }
}

TEST(SparseOracle, LiverAgreesWithDense) {
  const Volume liver = read_volume(kTestData + "/liver.inr.gz");
  const LabelOracle dense(liver, {}, "liver");
  const auto sparse = make_sparse_label_oracle(liver, {}, "liver");
  EXPECT_EQ(sparse->labels(), (std::vector<Label>{84, 85, 127, 255}));
  expect_agreement(dense, *sparse, {}, 4000, 2);
  const LabelOracleOptions two{{85, 127}};
  const LabelOracle dense_two(liver, two, "liver");
  const auto sparse_two = make_sparse_label_oracle(liver, two, "liver");
  EXPECT_EQ(sparse_two->labels(), (std::vector<Label>{85, 127}));
  expect_agreement(dense_two, *sparse_two, {}, 2000, 3);
}

ImageGeometry rotated_grid() {
  ImageGeometry g;
  g.size = {40, 36, 30};
  g.spacing_mm = {0.5, 0.6, 0.8};
  g.direction = rotation({1, -1, 2}, 0.5);
  g.origin_mm = {-12, 7, 30};
  return g;
}

TEST(SparseOracle, RotatedNestedLabelsAgreeWithDense) {
  const ImageGeometry g = rotated_grid();
  const Vec3 c = g.index_to_world({20, 18, 15});
  const Volume labels = sample_labels(make_nested_spheres(c, 3, 5.5, 8), g);
  const LabelOracle dense(labels, {}, "nested");
  const auto sparse = make_sparse_label_oracle(labels, {}, "nested");
  expect_agreement(dense, *sparse, {}, 3000, 4);
}

TEST(SparseOracle, VdbFileRoundTripAgreesInWorldCoordinates) {
  const fs::path folder = fs::temp_directory_path() / "volmesh_vdb_roundtrip";
  fs::remove_all(folder);
  fs::create_directories(folder);
  const ImageGeometry g = rotated_grid();
  const Vec3 c = g.index_to_world({20, 18, 15});
  const Volume labels = sample_labels(make_nested_spheres(c, 3, 5.5, 8), g);
  write_vdb(labels, folder / "labels.vdb", "labels");
  const auto read = read_vdb_oracle(folder / "labels.vdb", "labels", {}, {});
  const LabelOracle dense(labels, {}, "nested");
  // The file's grid frame starts at its first active voxel.
  const IndexBox active = object_box(labels, 0, true);
  const Vec3 shift{static_cast<double>(active.lo[0]) * g.spacing_mm.x, static_cast<double>(active.lo[1]) * g.spacing_mm.y,
                   static_cast<double>(active.lo[2]) * g.spacing_mm.z};
  expect_agreement(dense, *read, shift, 2000, 5);

  const Volume grey = sample_field([&](Vec3 p) { return 10 - norm(p - c); }, g);
  write_vdb(grey, folder / "grey.vdb", "density");
  GreyOracleOptions options;
  options.iso = 4;
  const auto read_grey = read_vdb_oracle(folder / "grey.vdb", "", options, {});
  const GreyLevelOracle dense_grey(grey, options, "grey");
  expect_agreement(dense_grey, *read_grey, {}, 2000, 6);  // a dense grey grid keeps voxel (0,0,0) active
  EXPECT_EQ(std::distance(fs::directory_iterator(folder), fs::directory_iterator()), 2) << "temporary left behind";
}

TEST(SparseOracle, SeedsOnFiftyBallsAndOnBothSidesOfAShell) {
  ImageGeometry g;
  g.size = {48, 48, 48};
  const auto balls = test::random_balls({9, 3, 45});
  const auto sparse = make_sparse_label_oracle(test::ball_label_image(g, balls, true), {}, "balls");
  const auto seeds = sparse->seeds();
  for (const auto& [center, r] : balls) {
    bool found = false;
    for (const SurfaceSeed& s : seeds) found |= std::abs(norm(s.point - center) - r) < 1.0;
    EXPECT_TRUE(found) << "no seed on the ball at " << to_string(center);
  }

  // A hollow ball: one component of label 1 with two boundary surfaces, both seeded.
  const Volume shell = sample_labels(
      AnalyticOracle({{[](Vec3 p) { return norm(p - Vec3{24, 24, 24}) - 12; }, 2}, {[](Vec3 p) { return norm(p - Vec3{24, 24, 24}) - 6; }, 2}},
                     [](const std::vector<bool>& in) { return in[0] && !in[1] ? 1 : 0; }, {{10, 10, 10}, {38, 38, 38}}, {1}),
      g);
  const auto hollow = make_sparse_label_oracle(shell, {}, "shell");
  bool inner = false, outer = false;
  for (const SurfaceSeed& s : hollow->seeds()) {
    const double r = norm(s.point - Vec3{24, 24, 24});
    inner |= std::abs(r - 6) < 1;
    outer |= std::abs(r - 12) < 1;
  }
  EXPECT_TRUE(inner);
  EXPECT_TRUE(outer);
}

TEST(SparseOracle, SlabsBuildTheSameOracle) {
  const ImageGeometry g = rotated_grid();
  const Volume labels = sample_labels(make_nested_spheres(g.index_to_world({20, 18, 15}), 3, 5.5, 8), g);
  const auto whole = make_sparse_label_oracle(labels, {}, "whole");
  const auto slabs = build_sparse_label_oracle(
      g,
      [&](const SlabSink& sink) {
        for (std::int64_t k0 = 0; k0 < g.size[2]; k0 += 7) {
          const std::int64_t depth = std::min<std::int64_t>(7, g.size[2] - k0);
          sink(k0, crop(labels, {{0, 0, k0}, {g.size[0], g.size[1], k0 + depth}}));
        }
      },
      {}, "slabs");
  expect_agreement(*whole, *slabs, {}, 2000, 7);
}

// Grey slabs of any depth build the grid the whole image does (the band needs the slices around each),
// inside above or below, with the object on the image's border, for every band width.
TEST(SparseOracle, GreySlabsBuildTheSameOracle) {
  const ImageGeometry g = rotated_grid();
  const Vec3 c = g.index_to_world({20, 18, 4});  // the ball is cut by the image's first layer
  const Volume grey = sample_field([&](Vec3 p) { return 10 - norm(p - c); }, g);
  for (const bool above : {true, false}) {
    GreyOracleOptions options;
    options.iso = above ? 4 : -4;
    options.inside_above = above;
    const Volume image = above ? grey : sample_field([&](Vec3 p) { return norm(p - c) - 10; }, g);
    const GreyLevelOracle dense(image, options, "grey");
    for (const int band : {0, 1, 2, 3})
      for (const std::int64_t depth : {std::int64_t{1}, std::int64_t{4}, g.size[2]}) {
        SCOPED_TRACE("band " + std::to_string(band) + ", slabs of " + std::to_string(depth) + (above ? ", inside above" : ", inside below"));
        const auto slabs = build_sparse_grey_oracle(
            g,
            [&](const SlabSink& sink) {
              for (std::int64_t k0 = 0; k0 < g.size[2]; k0 += depth)
                sink(k0, crop(image, {{0, 0, k0}, {g.size[0], g.size[1], std::min(k0 + depth, g.size[2])}}));
            },
            options, "slabs", band);
        expect_agreement(dense, *slabs, {}, 1500, 8);
        const auto whole = make_sparse_grey_oracle(image, options, "whole", band);
        const auto a = whole->seeds(), b = slabs->seeds();
        ASSERT_EQ(a.size(), b.size());
        for (std::size_t s = 0; s < a.size(); ++s) EXPECT_EQ(norm(a[s].point - b[s].point), 0.0);
      }
  }
}

TEST(SparseOracle, BadInput) {
  const auto expect = [](auto&& make, ErrorCode code, const std::string& fragment) {
    try {
      make();
      ADD_FAILURE() << "no error: " << fragment;
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), code) << e.what();
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  expect([] { read_vdb_oracle("/nonexistent/grid.vdb", "", {}, {}); }, ErrorCode::NoInput, "/nonexistent/grid.vdb: no such file");
  const fs::path garbage = fs::temp_directory_path() / "volmesh_garbage.vdb";
  std::ofstream(garbage) << "not a vdb file";
  expect([&] { read_vdb_oracle(garbage, "", {}, {}); }, ErrorCode::BadData, garbage.string() + ": not an OpenVDB file");
  ImageGeometry g;
  g.size = {4, 4, 4};
  expect([&] { make_sparse_label_oracle(Volume(g, ScalarType::UInt8), {}, "seg.nrrd"); }, ErrorCode::BadData, "seg.nrrd: label map is empty");
  Volume one(g, ScalarType::UInt8);
  std::get<VoxelBuffer<std::uint8_t>>(one.storage())[5] = 3;
  LabelOracleOptions smooth;
  smooth.smooth_sigma_mm = 1;
  expect([&] { make_sparse_label_oracle(one, smooth, "seg.nrrd"); }, ErrorCode::InvalidArgument, "seg.nrrd: the sparse (OpenVDB) label oracle has no smoothing");
  GreyOracleOptions options;
  options.iso = 50;
  expect([&] { make_sparse_grey_oracle(sample_field([](Vec3 p) { return p.x; }, g), options, "ct.nrrd"); }, ErrorCode::InvalidArgument,
         "ct.nrrd: isovalue 50");
  // Delivered in slabs: a NaN in the third slab is found at its index in the whole image.
  Volume nan = sample_field([](Vec3 p) { return p.x; }, g);
  std::get<VoxelBuffer<float>>(nan.storage())[static_cast<std::size_t>(nan.linear_index(1, 2, 3))] = std::nanf("");
  options.iso = 1.5;
  expect(
      [&] {
        build_sparse_grey_oracle(
            g, [&](const SlabSink& sink) { for (std::int64_t k = 0; k < 4; ++k) sink(k, crop(nan, {{0, 0, k}, {4, 4, k + 1}})); }, options, "ct.raw");
      },
      ErrorCode::BadData, "ct.raw: 1 voxels are NaN or infinite (first at index 1,2,3)");
}

// ---------------------------------------------------------------- damaged .vdb files (issue 15, rows 3, 4, 6, 26)

fs::path fresh_folder(const std::string& name) {
  const fs::path folder = fs::temp_directory_path() / ("volmesh_vdb_" + name);
  fs::remove_all(folder);
  fs::create_directories(folder);
  return folder;
}

std::string file_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void put_bytes(const fs::path& path, const std::string& bytes) { std::ofstream(path, std::ios::binary) << bytes; }

// A label grid of many leaves (random balls over a rotated, anisotropic, offset image), as `convert` writes it.
fs::path write_label_vdb(const fs::path& folder) {
  ImageGeometry g = rotated_grid();
  g.size = {96, 80, 64};
  const Volume labels = test::label_image(g, [balls = test::random_balls({11, 4, 60, 3, 8, 2, 12})](std::int64_t i, std::int64_t j, std::int64_t k) {
    for (std::size_t b = 0; b < balls.size(); ++b)
      if (norm(Vec3{double(i), double(j), double(k)} - balls[b].first) < balls[b].second) return static_cast<std::uint8_t>(1 + b % 5);
    return std::uint8_t{0};
  });
  const fs::path file = folder / "labels.vdb";
  write_vdb(labels, file, "labels");
  return file;
}

// Every way volmesh reads a .vdb file: the error it gives, if any.
std::optional<Error> read_every_way(const fs::path& file) {
  try {
    summarize_vdb(file, "");
    vdb_grid_is_grey(file, "");
    read_vdb_oracle(file, "", {}, {});
    return std::nullopt;
  } catch (const Error& e) {
    return e;
  }
}

void expect_one_line_naming(const Error& e, const fs::path& file) {
  const std::string what = e.what();
  EXPECT_EQ(what.rfind(file.string() + ": ", 0), 0u) << what;
  EXPECT_EQ(what.find('\n'), std::string::npos) << what;
  EXPECT_LT(what.size(), 600u) << what;  // no string of the file's quoted whole
}

TEST(VdbFile, MiddleOverwrittenWithFfIsRefusedNotACrash) {
  const fs::path file = write_label_vdb(fresh_folder("ff_middle"));
  std::string bytes = file_bytes(file);
  ASSERT_GT(bytes.size(), 20000u);
  bytes.replace(bytes.size() / 2, 500, 500, '\xff');
  put_bytes(file, bytes);
  const auto error = read_every_way(file);
  ASSERT_TRUE(error) << "a damaged leaf read without an error";
  EXPECT_EQ(error->code(), ErrorCode::BadData);
  EXPECT_NE(std::string(error->what()).find("damaged OpenVDB file"), std::string::npos) << error->what();
  expect_one_line_naming(*error, file);
}

TEST(VdbFile, DamageAnywhereIsReadOrRefusedInOneLine) {
  const fs::path folder = fresh_folder("damage_anywhere");
  const fs::path file = write_label_vdb(folder);
  const std::string good = file_bytes(file);
  const fs::path damaged = folder / "damaged.vdb";
  std::mt19937 rng(15);
  int refused = 0, tries = 0;
  for (std::size_t at = 0; at < good.size(); at += good.size() / 40 + 1)
    for (int kind = 0; kind < 3; ++kind) {
      std::string bytes = good;
      if (kind == 0) bytes.replace(at, 500, std::min<std::size_t>(500, bytes.size() - at), '\xff');
      if (kind == 1) bytes.replace(at, 8, std::min<std::size_t>(8, bytes.size() - at), '\0');
      if (kind == 2)
        for (std::size_t n = at; n < std::min(at + 16, bytes.size()); ++n) bytes[n] = static_cast<char>(rng());
      put_bytes(damaged, bytes);
      SCOPED_TRACE("kind " + std::to_string(kind) + " at byte " + std::to_string(at));
      ++tries;
      if (const auto error = read_every_way(damaged)) {
        ++refused;
        expect_one_line_naming(*error, damaged);
      }
    }
  // Most of a file is structure and compressed chunks: damage there must be found.
  EXPECT_GT(refused, tries / 2);
}

TEST(VdbFile, TruncatedIsRefusedBeforeReadingTheTree) {
  const fs::path folder = fresh_folder("truncated");
  const fs::path file = write_label_vdb(folder);
  const std::string good = file_bytes(file);
  const fs::path cut = folder / "cut.vdb";
  for (const std::size_t length : {std::size_t{0}, std::size_t{1}, std::size_t{8}, std::size_t{30}, std::size_t{100}, good.size() / 10,
                                   good.size() / 2, good.size() - 1}) {
    SCOPED_TRACE("cut to " + std::to_string(length) + " bytes");
    put_bytes(cut, good.substr(0, length));
    const auto error = read_every_way(cut);
    ASSERT_TRUE(error);
    EXPECT_EQ(error->code(), ErrorCode::BadData);
    expect_one_line_naming(*error, cut);
    if (length > 100) {
      EXPECT_NE(std::string(error->what()).find("truncated OpenVDB file"), std::string::npos) << error->what();
    }
  }
  const fs::path text = folder / "notes.vdb";
  put_bytes(text, "grid: labels\nsize: 96 80 64\n");
  const auto error = read_every_way(text);
  ASSERT_TRUE(error);
  EXPECT_NE(std::string(error->what()).find(text.string() + ": not an OpenVDB file"), std::string::npos) << error->what();
}

// Every linear transform OpenVDB simplifies an image frame to (affine, scale, uniform scale, translation,
// with and without an offset) is read back with the frame written.
TEST(VdbFile, EveryLinearTransformReadsBack) {
  const fs::path folder = fresh_folder("transforms");
  const std::vector<std::pair<Vec3, Vec3>> frames = {{{0.5, 0.6, 0.8}, {-12, 7, 30}}, {{0.5, 0.6, 0.8}, {0, 0, 0}}, {{0.7, 0.7, 0.7}, {0, 0, 0}},
                                                    {{0.7, 0.7, 0.7}, {3, -4, 5}},   {{1, 1, 1}, {3, -4, 5}},       {{1, 1, 1}, {0, 0, 0}}};
  for (const bool rotated : {false, true})
    for (const auto& [spacing, origin] : frames) {
      ImageGeometry g;
      g.size = {12, 10, 8};
      g.spacing_mm = spacing;
      g.origin_mm = origin;
      if (rotated) g.direction = rotation({1, -1, 2}, 0.5);
      Volume v(g, ScalarType::UInt8);
      {
        auto& voxels = std::get<VoxelBuffer<std::uint8_t>>(v.storage());
        std::fill(voxels.begin(), voxels.end(), std::uint8_t{2});
      }
      SCOPED_TRACE(to_string(spacing) + " at " + to_string(origin) + (rotated ? ", rotated" : ""));
      write_vdb(v, folder / "frame.vdb", "labels");
      const VolumeSummary read = summarize_vdb(folder / "frame.vdb", "");
      EXPECT_EQ(read.geometry.size, g.size);
      for (int a = 0; a < 3; ++a) {
        EXPECT_NEAR(read.geometry.spacing_mm[a], spacing[a], 1e-12);
        EXPECT_NEAR(read.geometry.origin_mm[a], origin[a], 1e-9);
      }
    }
}

// OpenVDB's delayed loading copied each file it opened to OPENVDB_TEMP_DIR (or TMPDIR) and mapped the copy
// (unlinked once mapped); a file it could not map, an empty one, left the copy behind. Nor may a copy exist
// while a grid with unread leaves (one without active voxels stays unread by a grey oracle) is in use.
TEST(VdbFile, ReadingLeavesNoTemporaryFile) {
  openvdb::initialize();
  const fs::path folder = fresh_folder("temp_files");
  const fs::path file = folder / "grey.vdb";
  auto grid = openvdb::FloatGrid::create(0.f);
  for (int k = 0; k < 20; ++k)
    for (int j = 0; j < 20; ++j)
      for (int i = 0; i < 20; ++i) grid->tree().setValue(openvdb::Coord(i, j, k), static_cast<float>(i));
  grid->tree().setValueOff(openvdb::Coord(100, 100, 100), 3.f);  // a leaf of inactive voxels only
  openvdb::io::File(file.string()).write({grid});
  const fs::path temp = folder / "openvdb_temp";
  fs::create_directories(temp);
  ::setenv("OPENVDB_TEMP_DIR", temp.c_str(), 1);
  ::setenv("TMPDIR", temp.c_str(), 1);
  {
    GreyOracleOptions options;
    options.iso = 9.5;
    const auto oracle = read_vdb_oracle(file, "", options, {});
    EXPECT_TRUE(fs::is_empty(temp)) << "a temporary copy of the file while its grid is in use";
    EXPECT_EQ(oracle->labels(), std::vector<Label>{1});
  }
  std::string bytes = file_bytes(write_label_vdb(folder));
  bytes.replace(bytes.size() / 2, 500, 500, '\xff');
  put_bytes(folder / "damaged.vdb", bytes);
  put_bytes(folder / "empty.vdb", "");
  for (const char* name : {"damaged.vdb", "empty.vdb"}) {
    EXPECT_TRUE(read_every_way(folder / name)) << name;
    EXPECT_TRUE(fs::is_empty(temp)) << "a temporary copy left by a failed read of " << name;
  }
  ::unsetenv("OPENVDB_TEMP_DIR");
  ::unsetenv("TMPDIR");
}

// io::File::write does not report a failed write: on a full disk `convert` left a short .vdb with exit 0.
// A file size limit makes writes fail the way a full disk does (EFBIG, with SIGXFSZ ignored).
TEST(VdbFile, WriteOnAFullDiskFailsAndLeavesNothing) {
  const fs::path folder = fresh_folder("full_disk");
  ImageGeometry g = rotated_grid();
  g.size = {96, 80, 64};
  const Volume grey = sample_field([&](Vec3 p) { return std::sin(p.x) * std::cos(p.y) + p.z; }, g);
  try {
    const test_support::FileSizeLimit limit(64 * 1024);
    write_vdb(grey, folder / "grey.vdb", "density");
    ADD_FAILURE() << "a write beyond the file size limit succeeded";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::CannotCreateOutput);
    EXPECT_EQ(std::string(e.what()).rfind((folder / "grey.vdb").string() + ": write failed", 0), 0u) << e.what();
  }
  EXPECT_TRUE(fs::is_empty(folder)) << "a short file or its temporary left behind";
  write_vdb(grey, folder / "grey.vdb", "density");
  EXPECT_EQ(summarize_vdb(folder / "grey.vdb", "").geometry.size, g.size);
}

// The check walks what OpenVDB reads for each way io::File writes: every compression setting, half floats,
// root tiles, file metadata of several types, several grids; instances and repeated names are refused.
TEST(VdbFile, FilesOpenVdbWritesInOtherWaysAreRead) {
  openvdb::initialize();
  const fs::path folder = fresh_folder("other_writers");
  auto density = openvdb::FloatGrid::create(-1.f);
  auto labels = openvdb::Int32Grid::create(0);
  {
    auto d = density->getAccessor();
    auto l = labels->getAccessor();
    for (int k = -20; k < 20; ++k)
      for (int j = -20; j < 20; ++j)
        for (int i = -20; i < 20; ++i)
          if (i * i + j * j + k * k < 300) {
            d.setValue(openvdb::Coord(i, j, k), 0.25f * static_cast<float>(i + 2 * j - k));
            l.setValue(openvdb::Coord(i, j, k), 1 + (i > 0) + (j > 0));
          }
    // A root tile (a whole 4096^3 block of one value), and an inactive value off the background.
    density->tree().addTile(3, openvdb::Coord(8192, 0, 0), 7.5f, true);
    d.setValueOff(openvdb::Coord(30, 30, 30), 3.f);
    labels->tree().addTile(3, openvdb::Coord(-4096, 0, 0), 4, true);
  }
  density->setName("density");
  labels->setName("labels");
  density->setTransform(openvdb::math::Transform::createLinearTransform(0.5));
  auto velocity = openvdb::Vec3SGrid::create();
  velocity->setName("velocity");
  velocity->tree().setValue(openvdb::Coord(1, 2, 3), openvdb::Vec3s(1, 0, 0));
  openvdb::MetaMap meta;
  meta.insertMeta("note", openvdb::StringMetadata("written by a test"));
  meta.insertMeta("count", openvdb::Int32Metadata(3));
  meta.insertMeta("flag", openvdb::BoolMetadata(true));
  meta.insertMeta("box", openvdb::Vec3IMetadata(openvdb::Vec3i(1, 2, 3)));
  meta.insertMeta("frame", openvdb::Mat4DMetadata(openvdb::math::Mat4d::identity()));
  float lowest = density->background(), highest = lowest;
  for (auto it = density->cbeginValueOn(); it; ++it) {
    lowest = std::min(lowest, *it);
    highest = std::max(highest, *it);
  }
  ASSERT_LT(lowest, -5.f);
  const fs::path file = folder / "grids.vdb";
  for (const std::uint32_t compression : {0u, 1u, 3u, 4u, 6u})
    for (const bool half : {false, true}) {
      SCOPED_TRACE("compression " + std::to_string(compression) + (half ? ", half floats" : ""));
      density->setSaveFloatAsHalf(half);
      openvdb::io::File out(file.string());
      out.setCompression(compression);
      out.write({density, labels, velocity}, meta);
      out.close();
      const VolumeSummary grey = summarize_vdb(file, "density");
      EXPECT_EQ(grey.type, ScalarType::Float32);
      EXPECT_EQ(grey.min, lowest);  // quarters below 2048: exact in half floats too
      EXPECT_EQ(grey.max, highest);
      EXPECT_EQ(grey.geometry.size[0], 8192 + 4096 - (-17));  // from the ball's first voxel to the tile's last
      EXPECT_NEAR(grey.geometry.spacing_mm.x, 0.5, 1e-12);
      const VolumeSummary label_map = summarize_vdb(file, "labels");
      ASSERT_EQ(label_map.labels.size(), 5u);
      EXPECT_EQ(label_map.labels.back().value, 4);
      EXPECT_EQ(label_map.labels.back().voxels, std::int64_t{4096} * 4096 * 4096);
      EXPECT_FALSE(vdb_grid_is_grey(file, "velocity"));  // metadata only: any type
      EXPECT_THROW(summarize_vdb(file, "velocity"), Error);
    }

  const auto expect_refused = [&](const std::string& name, const std::string& fragment) {
    try {
      summarize_vdb(file, name);
      ADD_FAILURE() << "grid " << name << " read";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::BadData);
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  openvdb::GridBase::Ptr copy = density->copyGrid();  // shares the tree: written as an instance
  copy->setName("copy");
  openvdb::io::File(file.string()).write({density, copy});
  EXPECT_NO_THROW(summarize_vdb(file, "density"));
  expect_refused("copy", "is an instance of another grid");
  auto other = labels->deepCopy();
  other->setName("density");
  openvdb::io::File(file.string()).write({density, other});
  expect_refused("density", "several grids named \"density\"");
  expect_refused("absent", "has no grid named \"absent\"");
}

// The dense readers refuse NaN and infinite voxels; a grid's values (or damage inside a compressed leaf,
// which reads as any value) are refused the same way.
TEST(VdbFile, NanValuesAreRefused) {
  openvdb::initialize();
  const fs::path file = fresh_folder("nan") / "nan.vdb";
  auto grid = openvdb::FloatGrid::create(0.f);
  grid->tree().setValue(openvdb::Coord(1, 2, 3), 5.f);
  grid->tree().setValue(openvdb::Coord(2, 2, 3), std::numeric_limits<float>::quiet_NaN());
  openvdb::io::File(file.string()).write({grid});
  try {
    summarize_vdb(file, "");
    ADD_FAILURE() << "a NaN value read";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::BadData);
    EXPECT_EQ(std::string(e.what()), file.string() + ": 1 grid values are NaN or infinite");
  }
  GreyOracleOptions options;
  options.iso = 1;
  EXPECT_THROW(read_vdb_oracle(file, "", options, {}), Error);
}

}  // namespace
}  // namespace volmesh
