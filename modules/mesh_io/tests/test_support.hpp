// Helpers shared by the mesh_io_tests sources: a per-test temporary folder, whole-file byte I/O, the
// leftover-temporary check, the two-label box and face comparison. Kept in one place so that the three test
// files cannot drift apart (they used to carry three copies, two of them with colliding folder names).
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstddef>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <system_error>
#include <vector>

#include "volmesh/mesh/primitives.hpp"
#include "volmesh/mesh/tet_mesh.hpp"
#include "volmesh/mesh_io/mesh_io.hpp"

namespace volmesh::test {

namespace fs = std::filesystem;

// A fresh folder for the running test, removed afterwards. The name holds the pid, so concurrent runs of the
// executable (ctest -j runs each case in its own process) do not share it, and the suite and test names, so
// no two tests do either.
class TempFolder {
 public:
  TempFolder() {
    const ::testing::TestInfo* test = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = "volmesh_mesh_io_tests_" + std::to_string(::getpid()) + "_" +
                       (test ? std::string(test->test_suite_name()) + "_" + test->name() : std::string("no_test"));
    // Parameterized and typed tests have '/' in their names; it must not make nested folders.
    for (char& c : name)
      if (c == '/') c = '_';
    path_ = fs::temp_directory_path() / name;
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempFolder() {
    std::error_code ec;  // a destructor must not throw; a leftover folder in /tmp is harmless
    fs::remove_all(path_, ec);
  }
  // Copies would remove the folder twice, the first time under the other's feet.
  TempFolder(const TempFolder&) = delete;
  TempFolder& operator=(const TempFolder&) = delete;

  fs::path operator/(const std::string& name) const { return path_ / name; }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

// The whole file, byte for byte ("" if it cannot be opened).
inline std::string read_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

inline void write_bytes(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out << bytes;
}

// The writers go through a ".tmp-*" file renamed into place; none may survive a write, whether it succeeded or not.
inline void expect_no_temporaries(const fs::path& folder) {
  for (const auto& entry : fs::directory_iterator(folder))
    EXPECT_NE(entry.path().filename().string().rfind(".tmp-", 0), 0u) << "left behind: " << entry.path();
}

// A 2 x 1 x 1 box of Kuhn tets, label 3 for x < 1 and 7 beyond: two tissues, an interface at x = 1 and three
// label pairs, (3, 0), (3, 7) and (7, 0).
inline TetMesh two_label_box() {
  return make_box_mesh({0, 0, 0}, {2, 1, 1}, {4, 2, 2}, [](Vec3 c) { return c.x < 1 ? 3 : 7; });
}

inline const MeshWriteOptions kBoxNames{{{3, "bone"}, {7, "brain"}}};

// The same faces in the same order, with the same vertex order and labels.
inline void expect_same_faces(const std::vector<Face>& a, const std::vector<Face>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].v, b[i].v) << "face " << i;
    EXPECT_EQ(a[i].inside, b[i].inside) << "face " << i;
    EXPECT_EQ(a[i].outside, b[i].outside) << "face " << i;
  }
}

}  // namespace volmesh::test
