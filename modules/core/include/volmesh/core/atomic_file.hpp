// Atomic output: write to a temporary path beside the target, then rename it into place.
// A crash, an exception or a cancellation before commit() leaves no file at the target path, and the
// destructor removes the temporary. Temporaries are named ".tmp-<pid>-<n>-<target name>", so they keep the
// target's extension (writers that pick a format from it still work) and never look like finished output.
#pragma once

#include <filesystem>
#include <memory>
#include <vector>

#include "volmesh/core/reporter.hpp"

namespace volmesh {

// Throws Error(CannotCreateOutput) naming `target` unless a file can be created there: its folder exists
// and takes a new file (one is created and removed: permissions, read-only mounts and ACLs all answer),
// and `target` is not a folder. For checking every output of a run before any work.
void check_can_create(const std::filesystem::path& target);

class AtomicOutput {
 public:
  // Throws Error(CannotCreateOutput) if the target's folder does not exist.
  explicit AtomicOutput(std::filesystem::path target);
  ~AtomicOutput();
  AtomicOutput(const AtomicOutput&) = delete;
  AtomicOutput& operator=(const AtomicOutput&) = delete;

  const std::filesystem::path& temporary() const { return temporary_; }
  const std::filesystem::path& target() const { return target_; }

  // Renames the temporary (a file or a folder) onto the target, replacing a file already there.
  // Throws Error(CannotCreateOutput) if the temporary was not written or the rename fails.
  void commit();

 private:
  std::filesystem::path target_;
  std::filesystem::path temporary_;
  bool committed_ = false;
};

// The files of one run, written all or nothing: each gets its temporary when added, and commit() renames
// them only once every one was written. Destroyed uncommitted (an error, a cancellation), the set removes
// every temporary and leaves every target as it was, a file already there included.
class OutputSet {
 public:
  // The temporary to write `target` to (an AtomicOutput's). Throws as AtomicOutput does.
  const std::filesystem::path& add(std::filesystem::path target);

  // Throws Error(CannotCreateOutput) if a temporary was not written, then Error(Cancelled) if `reporter`
  // asks to stop, both before any rename; then renames them in the order they were added (so the last
  // added, a run's report, appears last). The renames are beside their targets, on checked folders; one
  // that fails even so (the folder changed meanwhile) leaves those before it in place, and says so.
  void commit(const Reporter& reporter = null_reporter());

 private:
  std::vector<std::unique_ptr<AtomicOutput>> outputs_;
};

}  // namespace volmesh
