// A libFuzzer program for one target, chosen by the program's name: fuzz_<target> (pipelines/fuzz/run.sh).
#include <cstdio>
#include <cstdlib>
#include <string>

#include "support.hpp"

namespace {
volmesh::fuzz::Target run = nullptr;
}

extern "C" int LLVMFuzzerInitialize(int* argc, char*** argv) {
  const std::string program = *argc > 0 ? (*argv)[0] : "";
  const std::string name = program.substr(program.rfind("fuzz_") == std::string::npos ? program.size() : program.rfind("fuzz_") + 5);
  run = volmesh::fuzz::target(name);
  if (!run) {
    std::fprintf(stderr, "%s: the program's name must be fuzz_TARGET, TARGET one of: %s\n", program.c_str(), volmesh::fuzz::target_names());
    std::exit(64);
  }
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  run(data, size);
  return 0;
}
