// Process-wide allocator settings for the long-running tools and the server.
#pragma once

namespace rmgs::core {

// Keeps freed memory in the process for reuse instead of returning it to the kernel: blocks
// up to 32 MiB come from the heap rather than fresh mmaps, the heap grows in 256 MiB steps
// of address space, and its top is not trimmed below 512 MiB. Per-frame buffers (images, depth maps, point clouds) are then recycled
// without page faults, which cost more than the work on them on virtual machines. Peak
// resident memory is unchanged; memory freed after the peak is returned later or not at all.
// glibc only; a no-op elsewhere.
void keep_freed_memory();

}  // namespace rmgs::core
