// Mapping's parallel work kept off tracking's cores (issue 19, "Tracking first"). The
// niceness of the mapping threads (core/thread_priority.hpp) covers only their own serial
// work: the parallel loops they start (the rasterizer, GICP, the segment initialization)
// would otherwise run on TBB's shared workers, which keep tracking's priority, so on a
// 2-core machine a busy optimizer's loop took the core the front-end's LiDAR update wanted.
// Each mapping thread therefore runs inside a TBB arena of its own, at TBB's low arena
// priority (a worker serves tracking's loops first) and with a bounded number of threads:
// with one, the thread's loops run on that niced thread alone and never on a worker.
#pragma once

#include "core/thread_priority.hpp"

namespace rmgs::service {

// A core::ThreadEntry that runs a thread's loop in an arena of its own at TBB's low
// priority with at most `threads` threads, the calling thread included (0: as many as TBB
// would use, the machine's cores). std::invalid_argument for a negative count.
core::ThreadEntry mapping_arena_entry(int threads);

// The same, after raising the thread's niceness by `nice` (a warning naming `thread_name`
// when that cannot be applied; the thread then keeps tracking's priority).
core::ThreadEntry mapping_thread_entry(const char* thread_name, int nice, int threads);

}  // namespace rmgs::service
