#include <gtest/gtest.h>
#include <sched.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <numeric>
#include <stdexcept>
#include <vector>
#include <string>

#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include "volmesh/core/atomic_file.hpp"
#include "volmesh/core/error.hpp"
#include "volmesh/core/geometry.hpp"
#include "volmesh/core/input_file.hpp"
#include "volmesh/core/parallel.hpp"
#include "volmesh/core/reporter.hpp"
#include "volmesh/core/sha256.hpp"

namespace volmesh {
namespace {

ImageGeometry rotated_geometry() {
  ImageGeometry g;
  g.size = {10, 20, 30};
  g.spacing_mm = {0.5, 1.25, 3.0};
  g.origin_mm = {-12.5, 40.0, 7.75};
  g.direction = rotation({1, 2, 3}, 0.7);
  return g;
}

TEST(Error, ExitStatusesFollowSysexits) {
  EXPECT_EQ(exit_status(ErrorCode::InvalidArgument), 64);
  EXPECT_EQ(exit_status(ErrorCode::BadData), 65);
  EXPECT_EQ(exit_status(ErrorCode::NoInput), 66);
  EXPECT_EQ(exit_status(ErrorCode::Internal), 70);
  EXPECT_EQ(exit_status(ErrorCode::CannotCreateOutput), 73);
  EXPECT_EQ(exit_status(ErrorCode::Temporary), 75);
  EXPECT_EQ(exit_status(ErrorCode::Cancelled), 130);
}

TEST(Error, MessageIsFoldedToOneLine) {
  const Error e(ErrorCode::BadData, "a.nrrd:\n  itk said this\n\n  and that  \n");
  EXPECT_STREQ(e.what(), "a.nrrd:; itk said this; and that");
  EXPECT_EQ(e.code(), ErrorCode::BadData);
}

TEST(Error, AParameterIsNamedByEachFrontEnd) {
  const Error e(ErrorCode::InvalidArgument, "facet_size_mm", "-1 must be >= 0");
  EXPECT_STREQ(e.what(), "facet_size_mm -1 must be >= 0");
  EXPECT_EQ(e.parameter(), "facet_size_mm");
  EXPECT_EQ(e.message_naming("--facet-size"), "--facet-size -1 must be >= 0");
  const Error renamed = e.renamed("size");
  EXPECT_EQ(renamed.code(), ErrorCode::InvalidArgument);
  EXPECT_STREQ(renamed.what(), "size -1 must be >= 0");
  EXPECT_EQ(renamed.message_naming("--facetSize"), "--facetSize -1 must be >= 0");
  // An error about no parameter keeps its message whatever a front end calls things.
  const Error plain(ErrorCode::BadData, "a.nrrd: truncated");
  EXPECT_TRUE(plain.parameter().empty());
  EXPECT_EQ(plain.message_naming("--x"), "a.nrrd: truncated");
  EXPECT_STREQ(plain.renamed("y").what(), "a.nrrd: truncated");
}

// A message quoting a binary file must not send its bytes to the terminal (an ESC starts a control
// sequence); the excerpt is cut, and a backslash is escaped too so that "\x1b" cannot be forged.
TEST(Error, PrintableExcerptEscapesControlBytesAndCuts) {
  EXPECT_EQ(printable_excerpt("1 liver"), "1 liver");
  EXPECT_EQ(printable_excerpt(std::string_view("a\0b\x1b[2J\t\\\xff", 10)), "a\\x00b\\x1b[2J\\x09\\x5c\\xff");
  EXPECT_EQ(printable_excerpt(std::string(100, 'x'), 40), std::string(40, 'x') + "...");
}

TEST(Reporter, NullReporterNeverCancels) {
  EXPECT_FALSE(null_reporter().cancel_requested());
  EXPECT_NO_THROW(null_reporter().throw_if_cancelled("refine"));
}

TEST(Reporter, CancellationThrowsCancelled) {
  struct Cancelling : Reporter {
    bool cancel_requested() const override { return true; }
  } r;
  try {
    r.throw_if_cancelled("refine");
    FAIL() << "no throw";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::Cancelled);
    EXPECT_NE(std::string(e.what()).find("refine"), std::string::npos);
  }
}

TEST(Geometry, RotationIsOrthonormalAndProper) {
  const Mat3 r = rotation({1, 2, 3}, 0.7);
  const Mat3 p = r * r.transposed();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) EXPECT_NEAR(p.m[i][j], i == j ? 1.0 : 0.0, 1e-15);
  EXPECT_NEAR(r.determinant(), 1.0, 1e-15);
}

TEST(Geometry, IndexWorldRoundTrip) {
  const ImageGeometry g = rotated_geometry();
  const Vec3 index{3.25, -1.5, 17.0};
  const Vec3 back = g.world_to_index(g.index_to_world(index));
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(back[a], index[a], 1e-12);
}

TEST(Geometry, IndexAxesMapToScaledDirectionColumns) {
  const ImageGeometry g = rotated_geometry();
  for (int a = 0; a < 3; ++a) {
    Vec3 unit;
    unit[a] = 1;
    const Vec3 step = g.index_to_world(unit) - g.origin_mm;
    EXPECT_NEAR(norm(step), g.spacing_mm[a], 1e-12);
    EXPECT_NEAR(dot(step, g.direction.column(a)), g.spacing_mm[a], 1e-12);
  }
  EXPECT_EQ(g.index_to_world({0, 0, 0}), g.origin_mm);
}

TEST(Geometry, ValidateAcceptsRotatedAnisotropic) { EXPECT_NO_THROW(rotated_geometry().validate("x.nrrd")); }

void expect_bad(const ImageGeometry& g, const std::string& fragment) {
  try {
    g.validate("scan.nrrd");
    FAIL() << "accepted geometry that should be refused: " << fragment;
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::BadData);
    const std::string what = e.what();
    EXPECT_EQ(what.rfind("scan.nrrd: ", 0), 0u) << what;
    EXPECT_NE(what.find(fragment), std::string::npos) << what;
  }
}

TEST(Geometry, ValidateRefusesZeroNegativeAndNaNSpacing) {
  ImageGeometry g = rotated_geometry();
  g.spacing_mm.y = 0;
  expect_bad(g, "spacing");
  g.spacing_mm.y = -1;
  expect_bad(g, "spacing");
  g.spacing_mm.y = std::nan("");
  expect_bad(g, "spacing");
}

TEST(Geometry, ValidateRefusesNonOrthonormalDirection) {
  ImageGeometry g = rotated_geometry();
  g.direction.m[0][1] += 0.01;
  expect_bad(g, "not orthonormal");
  g.direction = Mat3::identity();
  g.direction.m[2][2] = 2;
  expect_bad(g, "not orthonormal");
}

TEST(Geometry, ValidateRefusesEmptySize) {
  ImageGeometry g = rotated_geometry();
  g.size[2] = 0;
  expect_bad(g, "size");
}


namespace fs = std::filesystem;

fs::path fresh_folder(const std::string& name) {
  const fs::path folder = fs::temp_directory_path() / ("volmesh_core_tests_" + name);
  fs::remove_all(folder);
  fs::create_directories(folder);
  return folder;
}

TEST(AtomicOutput, CommitRenamesTemporaryOntoTarget) {
  const fs::path folder = fresh_folder("commit");
  const fs::path target = folder / "mesh.nii.gz";
  {
    AtomicOutput out(target);
    EXPECT_EQ(out.temporary().parent_path(), folder);
    EXPECT_EQ(out.temporary().string().substr(out.temporary().string().size() - 7), ".nii.gz");
    std::ofstream(out.temporary()) << "data";
    EXPECT_FALSE(fs::exists(target));
    out.commit();
  }
  EXPECT_TRUE(fs::exists(target));
  EXPECT_EQ(std::distance(fs::directory_iterator(folder), fs::directory_iterator()), 1);
}

// A target name of 250 bytes is legal; its temporary's name must be too (the prefix made it 270: the write
// failed). The temporary keeps the extension.
TEST(AtomicOutput, LongestLegalNameIsWritten) {
  const fs::path folder = fresh_folder("long_name");
  const fs::path target = folder / (std::string(243, 'm') + ".nii.gz");
  {
    AtomicOutput out(target);
    EXPECT_LE(out.temporary().filename().string().size(), 255u);
    EXPECT_EQ(out.temporary().string().substr(out.temporary().string().size() - 7), ".nii.gz");
    std::ofstream(out.temporary()) << "data";
    EXPECT_TRUE(fs::exists(out.temporary()));
    out.commit();
  }
  EXPECT_TRUE(fs::exists(target));
  EXPECT_EQ(std::distance(fs::directory_iterator(folder), fs::directory_iterator()), 1);
}

TEST(AtomicOutput, FailureBeforeCommitLeavesNothing) {
  const fs::path folder = fresh_folder("abort");
  try {
    AtomicOutput out(folder / "mesh.vtu");
    std::ofstream(out.temporary()) << "half a mesh";
    throw Error(ErrorCode::Cancelled, "stop");
  } catch (const Error&) {
  }
  EXPECT_TRUE(fs::is_empty(folder));
}

TEST(AtomicOutput, MissingFolderIsCannotCreateOutput) {
  try {
    AtomicOutput out("/nonexistent/folder/mesh.vtu");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::CannotCreateOutput);
    EXPECT_NE(std::string(e.what()).find("/nonexistent/folder/mesh.vtu"), std::string::npos);
  }
}

std::string read_file(const fs::path& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

ErrorCode code_of(const std::function<void()>& action, std::string* message = nullptr) {
  try {
    action();
  } catch (const Error& e) {
    if (message) *message = e.what();
    return e.code();
  }
  ADD_FAILURE() << "no error thrown";
  return ErrorCode::Internal;
}

// Issue 15, row 16: "-o a.vtu -o full/a.msh" left a.vtu with exit 73. A set of outputs with one not
// written commits none: no target appears, the one already there keeps its content, no temporary stays.
TEST(OutputSet, OneUnwrittenOutputCommitsNone) {
  const fs::path folder = fresh_folder("set_partial");
  std::ofstream(folder / "a.vtu") << "the previous run's";
  {
    OutputSet set;
    std::ofstream(set.add(folder / "a.vtu")) << "new mesh";
    set.add(folder / "a.msh");  // its writer failed: nothing at the temporary
    std::string message;
    EXPECT_EQ(code_of([&] { set.commit(); }, &message), ErrorCode::CannotCreateOutput);
    EXPECT_NE(message.find("a.msh"), std::string::npos) << message;
  }
  EXPECT_EQ(read_file(folder / "a.vtu"), "the previous run's");
  EXPECT_EQ(std::distance(fs::directory_iterator(folder), fs::directory_iterator()), 1);
}

// Issue 15, row 15: a cancel once writing had started was ignored (exit 0, every output). Asked before the
// commit, it renames nothing.
TEST(OutputSet, CancelBeforeCommitLeavesNothing) {
  struct Cancelling : Reporter {
    bool cancel_requested() const override { return true; }
  } cancelling;
  const fs::path folder = fresh_folder("set_cancel");
  {
    OutputSet set;
    std::ofstream(set.add(folder / "a.vtu")) << "mesh";
    std::ofstream(set.add(folder / "a.report.json")) << "{}";
    EXPECT_EQ(code_of([&] { set.commit(cancelling); }), ErrorCode::Cancelled);
  }
  EXPECT_TRUE(fs::is_empty(folder));
}

TEST(OutputSet, CommitRenamesEveryOutput) {
  const fs::path folder = fresh_folder("set_commit");
  {
    OutputSet set;
    std::ofstream(set.add(folder / "a.vtu")) << "mesh";
    std::ofstream(set.add(folder / "a.report.json")) << "{}";
    EXPECT_TRUE(!fs::exists(folder / "a.vtu") && !fs::exists(folder / "a.report.json"));
    set.commit();
  }
  EXPECT_EQ(read_file(folder / "a.vtu"), "mesh");
  EXPECT_EQ(read_file(folder / "a.report.json"), "{}");
  EXPECT_EQ(std::distance(fs::directory_iterator(folder), fs::directory_iterator()), 2);
}

// Issue 15, row 16: unwritable outputs were found only after the meshing. check_can_create answers before.
TEST(CheckCanCreate, RefusesMissingFolderFolderTargetAndUnwritableFolder) {
  const fs::path folder = fresh_folder("can_create");
  EXPECT_NO_THROW(check_can_create(folder / "a.vtu"));
  EXPECT_TRUE(fs::is_empty(folder)) << "the probe file stayed";
  std::string message;
  EXPECT_EQ(code_of([&] { check_can_create(folder / "absent" / "a.vtu"); }, &message), ErrorCode::CannotCreateOutput);
  EXPECT_NE(message.find("does not exist"), std::string::npos) << message;
  fs::create_directory(folder / "dir.vtu");
  EXPECT_EQ(code_of([&] { check_can_create(folder / "dir.vtu"); }, &message), ErrorCode::CannotCreateOutput);
  EXPECT_NE(message.find("it is a folder"), std::string::npos) << message;
  std::ofstream(folder / "file") << "x";
  EXPECT_EQ(code_of([&] { check_can_create(folder / "file" / "a.vtu"); }, &message), ErrorCode::CannotCreateOutput);
  EXPECT_NE(message.find("is not a folder"), std::string::npos) << message;
  // A name longer than the file system holds (255 bytes on Linux's): refused here, not at the rename.
  EXPECT_EQ(code_of([&] { check_can_create(folder / (std::string(300, 'x') + ".msh")); }, &message), ErrorCode::CannotCreateOutput);
  EXPECT_NE(message.find("a file name of 304 bytes is longer than the 255"), std::string::npos) << message;
  EXPECT_NO_THROW(check_can_create(folder / (std::string(251, 'x') + ".msh")));
  // A folder without write permission; root passes permission checks, so it gets sysfs, which takes no
  // new file from anyone.
  const fs::path read_only = folder / "read_only";
  fs::create_directory(read_only);
  fs::permissions(read_only, fs::perms::owner_read | fs::perms::owner_exec);
  const fs::path unwritable = ::geteuid() == 0 ? fs::path("/sys") : read_only;
  EXPECT_EQ(code_of([&] { check_can_create(unwritable / "a.vtu"); }, &message), ErrorCode::CannotCreateOutput);
  EXPECT_NE(message.find("cannot write in folder " + unwritable.string()), std::string::npos) << message;
  fs::permissions(read_only, fs::perms::owner_all);
}

// FIPS 180-4 / NIST example vectors, including a message that needs a second padding block and one
// that spans many update calls.
TEST(Sha256, KnownVectors) {
  EXPECT_EQ(sha256_hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(sha256_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(sha256_hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  Sha256 million;
  const std::string chunk(1000, 'a');
  for (int i = 0; i < 1000; ++i) million.update(chunk);
  EXPECT_EQ(million.hex(), "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

TEST(Sha256, FolderDigestFollowsContentNotListingOrder) {
  namespace fs = std::filesystem;
  const fs::path a = fs::temp_directory_path() / ("volmesh-sha-a-" + std::to_string(::getpid()));
  const fs::path b = fs::temp_directory_path() / ("volmesh-sha-b-" + std::to_string(::getpid()));
  for (const fs::path& f : {a, b}) fs::create_directories(f / "sub");
  const auto write = [](const fs::path& p, const std::string& text) { std::ofstream(p, std::ios::binary) << text; };
  write(a / "x.dcm", "one");
  write(a / "sub" / "y.dcm", "two");
  write(b / "sub" / "y.dcm", "two");  // same files, created in the other order
  write(b / "x.dcm", "one");
  EXPECT_EQ(sha256_of_path(a), sha256_of_path(b));
  EXPECT_EQ(sha256_of_path(a / "x.dcm"), sha256_hex("one"));
  write(b / "sub" / "y.dcm", "twO");
  EXPECT_NE(sha256_of_path(a), sha256_of_path(b));
  try {
    sha256_of_path(a / "missing.dcm");
    ADD_FAILURE() << "no error for a missing file";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::NoInput);
  }
  fs::remove_all(a);
  fs::remove_all(b);
}

// check_input_file must refuse, by stat() alone, what would block a reader: a FIFO with no writer blocked
// `volmesh mesh` and `volmesh batch` (hashing its inputs) forever. alarm() turns a hang into a failure.
void expect_refused(const fs::path& path, const fs::path& named, const std::string& kind) {
  alarm(10);
  try {
    check_input_file(path);
    ADD_FAILURE() << path << " accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::NoInput);
    EXPECT_NE(std::string(e.what()).find(named.string() + ": is " + kind), std::string::npos) << e.what();
  }
  try {
    sha256_of_path(path);
    ADD_FAILURE() << path << " hashed";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::NoInput);
  }
  alarm(0);
}

TEST(InputFile, FifoSocketAndDeviceAreRefusedWithoutOpening) {
  const fs::path folder = fresh_folder("special");
  const fs::path fifo = folder / "p.nrrd";
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  expect_refused(fifo, fifo, "a named pipe (FIFO)");
  // A symbolic link is followed: to a FIFO refused (naming the link given), to a regular file fine.
  fs::create_symlink(fifo, folder / "link.nrrd");
  expect_refused(folder / "link.nrrd", folder / "link.nrrd", "a named pipe (FIFO)");
  expect_refused("/dev/null", "/dev/null", "a character device");
  const fs::path socket_path = folder / "s.nrrd";
  const int fd = socket(AF_UNIX, SOCK_STREAM, 0);
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  std::snprintf(address.sun_path, sizeof address.sun_path, "%s", socket_path.c_str());
  ASSERT_EQ(bind(fd, reinterpret_cast<const sockaddr*>(&address), sizeof address), 0);
  expect_refused(socket_path, socket_path, "a socket");
  close(fd);

  const fs::path file = folder / "a.nrrd";
  std::ofstream(file) << "NRRD0004\n";
  fs::create_symlink(file, folder / "good_link.nrrd");
  EXPECT_NO_THROW(check_input_file(file));
  EXPECT_NO_THROW(check_input_file(folder / "good_link.nrrd"));
  EXPECT_NO_THROW(check_input_file(folder / "missing.nrrd"));  // the reader says "no such file"
}

// A DICOM folder is read file by file: a FIFO among its files is refused, naming that file.
TEST(InputFile, FolderHoldingAFifoIsRefusedNamingIt) {
  const fs::path folder = fresh_folder("dicom_fifo");
  std::ofstream(folder / "0001.dcm") << "slice";
  std::ofstream(folder / "0002.dcm") << "slice";
  EXPECT_NO_THROW(check_input_file(folder));
  ASSERT_EQ(mkfifo((folder / "0003.dcm").c_str(), 0600), 0);
  expect_refused(folder, folder / "0003.dcm", "a named pipe (FIFO) in the folder " + folder.string());
}

// Every index once, in chunks that are the same for any thread count, so per-chunk sums combined in order
// give the same bits.
TEST(Parallel, ChunksCoverTheRangeOnceAndSumsDoNotDependOnTheThreadCount) {
  const std::size_t count = 100'003, grain = 1000;
  std::vector<double> reference;
  for (const int threads : {1, 2, 3, 8}) {
    std::vector<int> seen(count, 0);
    std::vector<double> sums(chunk_count(count, grain), 0);
    parallel_chunks(count, grain, threads, [&](std::size_t chunk, std::size_t begin, std::size_t end) {
      EXPECT_EQ(begin, chunk * grain);
      for (std::size_t i = begin; i < end; ++i) {
        ++seen[i];
        sums[chunk] += 1.0 / static_cast<double>(i + 1);
      }
    });
    EXPECT_EQ(std::count(seen.begin(), seen.end(), 1), static_cast<std::ptrdiff_t>(count)) << threads << " threads";
    if (reference.empty()) reference = sums;
    EXPECT_EQ(sums, reference) << threads << " threads";
  }
  EXPECT_EQ(chunk_count(0, grain), 0u);
  EXPECT_GE(resolve_threads(0), 1);
  EXPECT_EQ(resolve_threads(3), 3);
}

// "All cores" is the cores this process may use: under taskset (or a SLURM task's binding) one core is one
// thread, not the machine's count.
TEST(Parallel, AllCoresMeansTheCoresThisProcessMayUse) {
  cpu_set_t saved;
  ASSERT_EQ(sched_getaffinity(0, sizeof saved, &saved), 0);
  cpu_set_t one;
  CPU_ZERO(&one);
  for (int cpu = 0; cpu < CPU_SETSIZE; ++cpu)
    if (CPU_ISSET(cpu, &saved)) {
      CPU_SET(cpu, &one);
      break;
    }
  ASSERT_EQ(sched_setaffinity(0, sizeof one, &one), 0);
  const int threads = resolve_threads(0);
  sched_setaffinity(0, sizeof saved, &saved);
  EXPECT_EQ(threads, 1);
}

TEST(Parallel, AChunksExceptionIsRethrownOnTheCallersThread) {
  for (const int threads : {1, 4})
    EXPECT_THROW(parallel_chunks(64, 1, threads,
                                 [](std::size_t chunk, std::size_t, std::size_t) {
                                   if (chunk == 17) throw std::runtime_error("chunk 17");
                                 }),
                 std::runtime_error);
}

}  // namespace
}  // namespace volmesh
