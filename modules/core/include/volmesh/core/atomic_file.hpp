// Atomic output: write to a temporary path beside the target, then rename it into place.
// A crash, an exception or a cancellation before commit() leaves no file at the target path, and the
// destructor removes the temporary. Temporaries are named ".tmp-<pid>-<n>-<target name>", so they keep the
// target's extension (writers that pick a format from it still work) and never look like finished output.
#pragma once

#include <filesystem>

namespace volmesh {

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

}  // namespace volmesh
