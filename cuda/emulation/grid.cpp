#include "cuda/emulation/grid.hpp"

#include <sys/mman.h>

#include <boost/context/fiber.hpp>
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "cuda/emulation/fault.hpp"
#include "cuda/emulation/memory.hpp"
#include "cuda/emulation/runtime_state.hpp"

// The device language's built-in variables (device.hpp declares them).
uint3 threadIdx{};
uint3 blockIdx{};
dim3 blockDim{};
dim3 gridDim{};

namespace rmgs::cuda::emulation {
namespace {

namespace ctx = boost::context;

constexpr std::size_t kStackBytes = 256 * 1024;  // the kernels' frames are a few KB
constexpr unsigned kMaxThreads = 1024;

// Stack t serves thread t of every block, so a launch maps no memory after the first.
// Each has a guard page below it: an overflow faults (fault.hpp) instead of corrupting.
class StackPool {
 public:
  ctx::stack_context get(std::size_t t) {
    if (stacks_.size() <= t) stacks_.resize(t + 1, nullptr);
    if (!stacks_[t]) {
      void* p = mmap(nullptr, kStackBytes + kGuard, PROT_READ | PROT_WRITE,
                     MAP_PRIVATE | MAP_ANONYMOUS | MAP_NORESERVE, -1, 0);
      if (p == MAP_FAILED) throw std::bad_alloc();
      mprotect(p, kGuard, PROT_NONE);
      stacks_[t] = static_cast<char*>(p);
    }
    ctx::stack_context sc;
    sc.size = kStackBytes;
    sc.sp = stacks_[t] + kGuard + kStackBytes;
    return sc;
  }

 private:
  static constexpr std::size_t kGuard = 4096;
  std::vector<char*> stacks_;  // mapped for the process's lifetime
};
StackPool g_stacks;

struct PooledStack {  // Boost.Context's StackAllocator concept
  std::size_t index;
  ctx::stack_context allocate() { return g_stacks.get(index); }
  void deallocate(ctx::stack_context&) noexcept {}
};

enum class State : std::uint8_t { kRunnable, kBlockBarrier, kWarpOp, kDone };

struct Thread {
  ctx::fiber fiber;
  State state = State::kRunnable;
  WarpOp op = WarpOp::kAny;
  unsigned mask = 0, delta = 0;
  std::uint64_t value = 0;  // the predicate or operand; the result once released
};

struct Run {
  const char* kernel;
  const std::function<void()>* body;
  std::vector<Thread> threads;
  ctx::fiber scheduler;  // the scheduler's continuation while a thread runs
  std::size_t current = 0;
  std::string error;
};
Run* g_run = nullptr;

uint3 thread_index(std::size_t t) {
  const std::size_t xy = std::size_t(blockDim.x) * blockDim.y;
  return {unsigned(t % blockDim.x), unsigned(t / blockDim.x % blockDim.y), unsigned(t / xy)};
}

// Back to the scheduler; returns when this thread's barrier is released.
void suspend() {
  g_run->scheduler = std::move(g_run->scheduler).resume();
}

// "0-31, 40, 42-43"
std::string ranges(const std::vector<std::size_t>& ids) {
  std::string s;
  for (std::size_t i = 0; i < ids.size();) {
    std::size_t j = i;
    while (j + 1 < ids.size() && ids[j + 1] == ids[j] + 1)
      ++j;
    if (!s.empty()) s += ", ";
    s += std::to_string(ids[i]);
    if (j > i) s += "-" + std::to_string(ids[j]);
    i = j + 1;
  }
  return s;
}

const char* op_name(WarpOp op) {
  switch (op) {
    case WarpOp::kShuffleDown:
      return "__shfl_down_sync";
    case WarpOp::kBallot:
      return "__ballot_sync";
    case WarpOp::kAny:
      return "__any_sync";
  }
  return "?";
}

// Releases the warps whose lanes all wait at the same warp operation. False with run.error
// set when such a warp breaks a rule.
bool release_warps(Run& run, bool& released) {
  const std::size_t n = run.threads.size();
  for (std::size_t w0 = 0; w0 < n; w0 += 32) {
    const std::size_t lanes = std::min<std::size_t>(32, n - w0);
    Thread* lane = &run.threads[w0];
    bool all = true;
    for (std::size_t l = 0; l < lanes && all; ++l)
      all = lane[l].state == State::kWarpOp;
    if (!all) continue;
    const unsigned full = lanes == 32 ? 0xffffffffu : (1u << lanes) - 1u;
    for (std::size_t l = 0; l < lanes; ++l) {
      if (lane[l].op != lane[0].op) {
        run.error = "warp " + std::to_string(w0 / 32) + ": lane 0 is at " + op_name(lane[0].op) +
                    " but lane " + std::to_string(l) + " at " + op_name(lane[l].op);
        return false;
      }
      if (lane[l].mask != full) {
        char buf[96];
        std::snprintf(buf, sizeof buf, "mask 0x%08x, not the warp's %zu lanes (0x%08x)",
                      lane[l].mask, lanes, full);
        run.error = "warp " + std::to_string(w0 / 32) + ", lane " + std::to_string(l) + ": " +
                    op_name(lane[l].op) + " with " + buf;
        return false;
      }
    }
    std::uint64_t in[32], votes = 0;
    for (std::size_t l = 0; l < lanes; ++l) {
      in[l] = lane[l].value;
      if (in[l] != 0) votes |= 1ull << l;
    }
    for (std::size_t l = 0; l < lanes; ++l) {
      Thread& t = lane[l];
      switch (t.op) {
        case WarpOp::kShuffleDown: {
          const std::size_t src = l + t.delta;
          t.value = src < lanes ? in[src] : in[l];
          break;
        }
        case WarpOp::kBallot:
          t.value = votes;
          break;
        case WarpOp::kAny:
          t.value = votes != 0;
          break;
      }
      t.state = State::kRunnable;
    }
    released = true;
  }
  return true;
}

// After a pass in which no thread could run: releases what can be released. False when the
// block finished or (run.error set) is stuck.
bool release(Run& run) {
  bool released = false;
  if (!release_warps(run, released)) return false;
  if (released) return true;
  std::vector<std::size_t> done, at_block, at_warp;
  std::size_t count = 0;
  for (std::size_t t = 0; t < run.threads.size(); ++t) {
    const Thread& th = run.threads[t];
    if (th.state == State::kDone) done.push_back(t);
    if (th.state == State::kWarpOp) at_warp.push_back(t);
    if (th.state == State::kBlockBarrier) {
      at_block.push_back(t);
      count += th.value != 0;
    }
  }
  if (done.size() == run.threads.size()) return false;
  if (at_block.size() == run.threads.size()) {
    for (Thread& th : run.threads) {
      th.value = count;
      th.state = State::kRunnable;
    }
    return true;
  }
  std::string e = "stuck:";
  if (!at_block.empty()) e += " threads " + ranges(at_block) + " wait at __syncthreads;";
  if (!at_warp.empty()) e += " threads " + ranges(at_warp) + " wait at a warp operation;";
  if (!done.empty()) e += " threads " + ranges(done) + " have exited;";
  e.pop_back();
  run.error = e + " (a barrier every thread of its block or warp must reach)";
  return false;
}

ctx::fiber thread_entry(ctx::fiber&& scheduler) {
  g_run->scheduler = std::move(scheduler);
  try {
    (*g_run->body)();
  } catch (const std::exception& e) {  // not catch (...): Boost.Context unwinds with its own
    g_run->error = std::string("exception in kernel code: ") + e.what();
  }
  g_run->threads[g_run->current].state = State::kDone;
  return std::move(g_run->scheduler);
}

void run_block(Run& run, std::size_t n) {
  run.threads.clear();
  run.threads.resize(n);
  for (std::size_t t = 0; t < n; ++t)
    run.threads[t].fiber = ctx::fiber(std::allocator_arg, PooledStack{t}, thread_entry);
  for (std::size_t pass = 0;; ++pass) {
    const bool descending = pass % 2 == 1;
    for (std::size_t k = 0; k < n; ++k) {
      const std::size_t t = descending ? n - 1 - k : k;
      Thread& th = run.threads[t];
      if (th.state != State::kRunnable) continue;
      run.current = t;
      threadIdx = thread_index(t);
      th.fiber = std::move(th.fiber).resume();
      if (!run.error.empty()) break;
    }
    if (!run.error.empty() || !release(run)) break;
  }
  run.threads.clear();  // unwinds the stacks of threads left waiting after an error
}

std::string dims(dim3 d) {
  return "(" + std::to_string(d.x) + ", " + std::to_string(d.y) + ", " + std::to_string(d.z) + ")";
}

}  // namespace

int block_barrier(int predicate) {
  Thread& t = g_run->threads[g_run->current];
  t.state = State::kBlockBarrier;
  t.value = predicate != 0;
  suspend();
  return int(t.value);
}

std::uint64_t warp_op(WarpOp op, unsigned mask, std::uint64_t value, unsigned delta) {
  Thread& t = g_run->threads[g_run->current];
  t.state = State::kWarpOp;
  t.op = op;
  t.mask = mask;
  t.value = value;
  t.delta = delta;
  suspend();
  return t.value;
}

bool describe_running_thread(char* buf, std::size_t size) {
  if (!g_run) return false;
  const uint3 t = threadIdx, b = blockIdx;
  std::snprintf(buf, size, "kernel %s, block (%u, %u, %u), thread (%u, %u, %u)", g_run->kernel, b.x,
                b.y, b.z, t.x, t.y, t.z);
  return true;
}

void run_grid(const char* kernel, dim3 grid, dim3 block, const std::function<void()>& body) {
  std::lock_guard<std::recursive_mutex> lock(runtime_mutex());
  const std::string where =
      std::string("kernel ") + kernel + " <<<" + dims(grid) + ", " + dims(block) + ">>>";
  const unsigned long long threads = 1ull * block.x * block.y * block.z;
  if (grid.x == 0 || grid.y == 0 || grid.z == 0 || grid.x > 0x7fffffffu || grid.y > 65535 ||
      grid.z > 65535 || threads == 0 || threads > kMaxThreads || block.z > 64) {
    raise_error(cudaErrorInvalidConfiguration,
                where +
                    ": invalid configuration (grid dimensions must be >= 1, x < 2^31, "
                    "y, z <= 65535; 1 to 1024 threads per block, z <= 64)");
    return;
  }
  if (g_run) {
    raise_error(cudaErrorLaunchFailure, where + ": launched from inside a kernel");
    return;
  }
  install_fault_handler();
  DeviceAccess access;
  Run run{kernel, &body, {}, {}, 0, {}};
  g_run = &run;
  gridDim = grid;
  blockDim = block;
  for (unsigned z = 0; z < grid.z && run.error.empty(); ++z)
    for (unsigned y = 0; y < grid.y && run.error.empty(); ++y)
      for (unsigned x = 0; x < grid.x && run.error.empty(); ++x) {
        blockIdx = {x, y, z};
        run_block(run, threads);
        if (!run.error.empty()) run.error = "block " + dims(dim3(x, y, z)) + ": " + run.error;
      }
  g_run = nullptr;
  if (!run.error.empty()) raise_error(cudaErrorLaunchFailure, where + ", " + run.error);
}

}  // namespace rmgs::cuda::emulation
