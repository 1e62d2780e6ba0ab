#include "support.hpp"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "volmesh/core/error.hpp"
#include "volmesh/image/io.hpp"
#include "volmesh/mesh_io/mesh_io.hpp"
#include "volmesh/oracle_vdb/vdb_oracle.hpp"
#include "volmesh/pipeline/batch.hpp"
#include "volmesh/pipeline/mesh_case.hpp"

namespace volmesh::fuzz {

namespace fs = std::filesystem;

namespace {

// The readers take paths: each input is written to one scratch file per process (under TMPDIR), named
// with the extension that picks the reader, and overwritten by the next input. The folder goes at exit.
struct ScratchFolder {
  fs::path path = fs::temp_directory_path() / ("volmesh_fuzz_" + std::to_string(::getpid()));
  ~ScratchFolder() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

fs::path scratch(const std::uint8_t* data, std::size_t size, const std::string& name) {
  static const ScratchFolder folder;
  const fs::path path = folder.path / name;
  fs::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary | std::ios::trunc).write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return path;
}

// The fuzzer's memory limit (2 GB by default) is below this machine's memory, which the readers allow a
// header to claim: a claim the bytes cannot hold is what the checks refuse, a large honest one is not a bug.
ReadOptions read_options() {
  ReadOptions options;
  options.max_bytes = std::uint64_t{256} << 20;
  return options;
}

template <class F>
void refusing(F&& read) {
  try {
    read();
  } catch (const Error&) {
    // A refusal in one line is the expected outcome for most inputs.
  }
}

void image(const std::uint8_t* data, std::size_t size, const char* name) {
  const fs::path path = scratch(data, size, name);
  refusing([&] { read_volume(path, read_options()); });
}

void nrrd(const std::uint8_t* d, std::size_t n) { image(d, n, "input.nrrd"); }
// A 3D Slicer segmentation: volmesh's own NRRD reader (seg_nrrd.cpp), layers and segment fields, read with
// an overlap rule so that the decoding runs to the end rather than stopping at the first shared voxel.
void seg(const std::uint8_t* d, std::size_t n) {
  const fs::path path = scratch(d, n, "input.seg.nrrd");
  ReadOptions options = read_options();
  options.overlap = OverlapRule::Last;
  refusing([&] { read_volume(path, options); });
}
void nifti(const std::uint8_t* d, std::size_t n) { image(d, n, "input.nii"); }
void metaimage(const std::uint8_t* d, std::size_t n) { image(d, n, "input.mha"); }
void inr(const std::uint8_t* d, std::size_t n) { image(d, n, "input.inr"); }

// One file in a folder of its own, read as a series. The series is read in a child process (GDCM's
// assertions abort); a sanitizer report there comes back as an Internal error, which is a finding here.
// The child's coverage does not reach libFuzzer: it guides the fuzzer through the check of the file's
// elements, which runs before the fork; past it the target finds crashes without guidance.
void dicom(const std::uint8_t* d, std::size_t n) {
  const fs::path file = scratch(d, n, "dicom/slice.dcm");
  try {
    read_volume(file.parent_path(), read_options());
  } catch (const Error& e) {
    if (e.code() != ErrorCode::Internal) return;
    std::fprintf(stderr, "%s\n", e.what());
    std::abort();
  }
}

void vdb(const std::uint8_t* d, std::size_t n) {
  const fs::path path = scratch(d, n, "input.vdb");
  GreyOracleOptions grey;
  grey.iso = 0;
  refusing([&] { vdb_grid_is_grey(path, ""); });
  refusing([&] { read_vdb_oracle(path, "", grey, {}); });
  refusing([&] { summarize_vdb(path, ""); });
}

void mesh(const std::uint8_t* data, std::size_t size, const char* name) {
  const fs::path path = scratch(data, size, name);
  refusing([&] { read_mesh(path); });
}

void msh(const std::uint8_t* d, std::size_t n) { mesh(d, n, "input.msh"); }
void vtu(const std::uint8_t* d, std::size_t n) { mesh(d, n, "input.vtu"); }
void medit(const std::uint8_t* d, std::size_t n) { mesh(d, n, "input.mesh"); }

void tissues(const std::uint8_t* d, std::size_t n) {
  const fs::path path = scratch(d, n, "tissues.txt");
  refusing([&] { read_tissues(path); });
}

void manifest(const std::uint8_t* d, std::size_t n) {
  const fs::path path = scratch(d, n, "manifest.csv");
  refusing([&] { read_manifest(path); });
}

struct Named {
  std::string_view name;
  Target run;
};
constexpr Named kTargets[] = {{"nrrd", nrrd}, {"seg", seg}, {"nifti", nifti}, {"metaimage", metaimage}, {"inr", inr}, {"dicom", dicom},
                              {"vdb", vdb},   {"msh", msh},     {"vtu", vtu},             {"medit", medit}, {"manifest", manifest},
                              {"tissues", tissues}};

}  // namespace

Target target(std::string_view name) {
  for (const Named& t : kTargets)
    if (t.name == name) return t.run;
  return nullptr;
}

const char* target_names() { return "nrrd seg nifti metaimage inr dicom vdb msh vtu medit manifest tissues"; }

}  // namespace volmesh::fuzz
