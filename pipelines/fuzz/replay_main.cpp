// fuzz_replay TARGET FILE_OR_FOLDER...: runs a target once on each file (a folder: each file in it, in name
// order), as CI does with the committed corpora; a crash or an exception other than a refusal fails it.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <vector>

#include "support.hpp"

int main(int argc, char** argv) {
  namespace fs = std::filesystem;
  const volmesh::fuzz::Target run = argc >= 3 ? volmesh::fuzz::target(argv[1]) : nullptr;
  if (!run) {
    std::fprintf(stderr, "usage: fuzz_replay TARGET FILE_OR_FOLDER...  (TARGET: %s)\n", volmesh::fuzz::target_names());
    return 64;
  }
  std::vector<fs::path> files;
  for (int a = 2; a < argc; ++a) {
    if (!fs::is_directory(argv[a])) {
      files.emplace_back(argv[a]);
      continue;
    }
    std::vector<fs::path> inside;
    for (const auto& entry : fs::directory_iterator(argv[a]))
      if (entry.is_regular_file()) inside.push_back(entry.path());
    std::sort(inside.begin(), inside.end());
    files.insert(files.end(), inside.begin(), inside.end());
  }
  if (files.empty()) {
    std::fprintf(stderr, "fuzz_replay: no input file given\n");
    return 66;
  }
  for (const fs::path& file : files) {
    std::ifstream in(file, std::ios::binary);
    if (!in) {
      std::fprintf(stderr, "fuzz_replay: %s: cannot open\n", file.c_str());
      return 66;
    }
    const std::vector<char> bytes{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
    run(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
  }
  std::printf("%s: %zu inputs replayed\n", argv[1], files.size());
  return 0;
}
