// Deterministic parallel loops over index ranges, for the per-element passes (checking, quality).
//
// The range is cut into chunks of a fixed size that does not depend on the thread count; threads take chunks
// in any order, but each chunk's work sees only its own indices, and results kept per chunk are combined in
// chunk order. So a reduction (a floating-point sum included) gives the same bits with 1 thread or 16: the
// output of a run does not depend on --threads (architecture.md, convention 5).
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <thread>
#include <vector>

namespace volmesh {

// The threads a run uses: `requested`, or when it is 0 every core this process may run on (its CPU affinity:
// a SLURM task's or taskset's cores, not the whole machine's), at least 1.
int resolve_threads(int requested) noexcept;

// Calls body(chunk, begin, end) for chunk = 0 .. chunk_count(count, grain) - 1, covering [0, count) in order,
// on up to `threads` threads (the calling one among them; 1 or less: all on the caller, in chunk order). The
// first exception a chunk throws is rethrown here once every thread has stopped; chunks not yet started are
// skipped then.
void parallel_chunks(std::size_t count, std::size_t grain, int threads, const std::function<void(std::size_t chunk, std::size_t begin, std::size_t end)>& body);

// A team of threads for many short parallel loops in a row (a refinement batch's loops take a fraction of a
// millisecond): between loops its threads spin for up to kSpin before they sleep, where a pool's sleeping
// workers took ~0.15 ms to wake on these virtual machines, as long as the loop itself. Chunks are handed
// out as by parallel_chunks, with the same guarantees. One caller at a time; the caller runs chunks too.
class ThreadTeam {
 public:
  explicit ThreadTeam(int threads);
  ~ThreadTeam();
  ThreadTeam(const ThreadTeam&) = delete;
  ThreadTeam& operator=(const ThreadTeam&) = delete;

  void chunks(std::size_t count, std::size_t grain, const std::function<void(std::size_t chunk, std::size_t begin, std::size_t end)>& body);

 private:
  struct State;
  void work(std::uint64_t seen);
  std::unique_ptr<State> state_;
  std::vector<std::thread> workers_;
};

inline std::size_t chunk_count(std::size_t count, std::size_t grain) { return grain == 0 ? 0 : (count + grain - 1) / grain; }

}  // namespace volmesh
