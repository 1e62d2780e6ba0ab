#include "volmesh/core/parallel.hpp"

#include <sched.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <exception>
#include <map>
#include <memory>
#include <mutex>
#include <thread>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

namespace volmesh {

int resolve_threads(int requested) noexcept {
  if (requested > 0) return requested;
  // The cores this process may run on: a SLURM task, taskset or a container's cpuset gets its share, where
  // hardware_concurrency() counts every core of the machine and would oversubscribe a shared node.
  cpu_set_t allowed;
  CPU_ZERO(&allowed);
  if (sched_getaffinity(0, sizeof allowed, &allowed) == 0 && CPU_COUNT(&allowed) > 0) return CPU_COUNT(&allowed);
  return static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

namespace {

// One arena per thread count, made on first use and kept: TBB's workers stay alive between calls, so a
// loop of a few microseconds' work per chunk (a refinement batch) does not pay for starting threads.
tbb::task_arena& arena(int threads) {
  static std::mutex mutex;
  static std::map<int, std::unique_ptr<tbb::task_arena>> arenas;
  std::lock_guard<std::mutex> lock(mutex);
  std::unique_ptr<tbb::task_arena>& a = arenas[threads];
  if (!a) a = std::make_unique<tbb::task_arena>(threads);
  return *a;
}

}  // namespace

void parallel_chunks(std::size_t count, std::size_t grain, int threads, const std::function<void(std::size_t, std::size_t, std::size_t)>& body) {
  const std::size_t chunks = chunk_count(count, grain);
  const auto run = [&](std::size_t c) { body(c, c * grain, std::min(count, (c + 1) * grain)); };
  const std::size_t workers = std::min<std::size_t>(static_cast<std::size_t>(std::max(threads, 1)), chunks);
  if (workers <= 1) {
    for (std::size_t c = 0; c < chunks; ++c) run(c);
    return;
  }
  // TBB cancels the chunks not yet started when one throws, and rethrows that exception here.
  arena(static_cast<int>(workers)).execute([&] {
    tbb::parallel_for(
        tbb::blocked_range<std::size_t>(0, chunks, 1),
        [&](const tbb::blocked_range<std::size_t>& r) {
          for (std::size_t c = r.begin(); c != r.end(); ++c) run(c);
        },
        tbb::simple_partitioner());
  });
}

struct ThreadTeam::State {
  std::mutex mutex;
  std::condition_variable wake;
  std::atomic<std::uint64_t> generation{0};  // one more for each loop, and for the stop
  std::atomic<bool> stop{false};             // set before the generation changes
  // The current loop.
  const std::function<void(std::size_t, std::size_t, std::size_t)>* body = nullptr;
  std::size_t count = 0, grain = 1, chunks = 0;
  std::atomic<std::size_t> next{0};
  std::atomic<int> finished{0};
  std::atomic<bool> failed{false};
  std::exception_ptr error;
  std::mutex error_mutex;

  void run_chunks() {
    for (std::size_t c; !failed.load(std::memory_order_relaxed) && (c = next.fetch_add(1)) < chunks;) {
      try {
        (*body)(c, c * grain, std::min(count, (c + 1) * grain));
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
        failed = true;
      }
    }
  }
};

namespace {

constexpr auto kSpin = std::chrono::milliseconds(2);

// One step of a spin wait. Every 64th step yields the core: with more threads than cores (--threads above
// the core count, or a container's CPU quota below what the machine shows) the thread being waited for may
// need this one's core. Without it, skull-S with 4 threads on 2 cores refined in 24 s instead of 4.3 s:
// each batch's barrier spun out whole time slices.
inline void cpu_relax(unsigned spins) {
  if (spins % 64 == 0) {
    std::this_thread::yield();
    return;
  }
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#else
  std::this_thread::yield();
#endif
}

}  // namespace

ThreadTeam::ThreadTeam(int threads) : state_(std::make_unique<State>()) {
  for (int t = 1; t < threads; ++t) workers_.emplace_back([this] { work(0); });
}

ThreadTeam::~ThreadTeam() {
  {
    std::lock_guard<std::mutex> lock(state_->mutex);
    state_->stop = true;
    ++state_->generation;
  }
  state_->wake.notify_all();
  for (std::thread& t : workers_) t.join();
}

void ThreadTeam::work(std::uint64_t seen) {
  State& s = *state_;
  while (true) {
    // Spin for a while, then sleep until the next loop.
    const auto until = std::chrono::steady_clock::now() + kSpin;
    for (unsigned spins = 1; s.generation.load(std::memory_order_acquire) == seen; ++spins) {
      if (spins % 1024 == 0 && std::chrono::steady_clock::now() > until) {
        std::unique_lock<std::mutex> lock(s.mutex);
        s.wake.wait(lock, [&] { return s.generation.load() != seen; });
        break;
      }
      cpu_relax(spins);
    }
    // Not under the mutex: the caller holds it while it starts a loop, and a spinning worker that saw the
    // loop start and then blocked on the mutex slept through most of the loop (waking takes ~0.1 ms on
    // these virtual machines): the caller waited for it at the end of every loop.
    seen = s.generation.load(std::memory_order_acquire);
    if (s.stop.load(std::memory_order_acquire)) return;
    s.run_chunks();
    s.finished.fetch_add(1, std::memory_order_acq_rel);
  }
}

void ThreadTeam::chunks(std::size_t count, std::size_t grain, const std::function<void(std::size_t, std::size_t, std::size_t)>& body) {
  State& s = *state_;
  const std::size_t chunks = chunk_count(count, grain);
  if (workers_.empty() || chunks <= 1) {
    for (std::size_t c = 0; c < chunks; ++c) body(c, c * grain, std::min(count, (c + 1) * grain));
    return;
  }
  s.body = &body;
  s.count = count;
  s.grain = grain;
  s.chunks = chunks;
  s.next = 0;
  s.finished = 0;
  s.failed = false;
  s.error = nullptr;
  {
    std::lock_guard<std::mutex> lock(s.mutex);
    ++s.generation;
  }
  s.wake.notify_all();
  s.run_chunks();
  // Every worker joins each loop (it may find no chunk left), so the next loop cannot start while one is
  // still in this one.
  for (unsigned spins = 1; s.finished.load(std::memory_order_acquire) < static_cast<int>(workers_.size()); ++spins) cpu_relax(spins);
  if (s.error) std::rethrow_exception(s.error);
}

}  // namespace volmesh
