// The TBB worker pool is shared by tracking and mapping: the front-end's LiDAR update, the
// optimizer's rasterizer and loop closure's registration all run their parallel loops on
// the same worker threads. A Linux thread inherits the niceness of the thread that creates
// it, and TBB creates workers lazily from whichever thread first needs them; if that were a
// niced mapping thread, workers would stay niced and slow the front-end's own parallel loops.
// start_worker_pool() creates every worker from the calling (tracking-priority) thread
// first. What it cannot do: give mapping's parallel work a lower priority than tracking's,
// since both use the same workers (docs/service.md, "Tracking first").
#pragma once

namespace rmgs::service {

// Makes TBB start all its workers now, from the calling thread (waits until each has joined
// one parallel loop, or 0.5 s); only the first call in a process does the work. Returns how
// many threads took part in that first call, the caller included.
int start_worker_pool();

}  // namespace rmgs::service
