// Crash reports for the emulator's memory checks (memory.hpp): a SIGSEGV/SIGBUS handler that
// says where the bad access came from (the kernel, block and thread running, or host code
// touching device memory) before the process dies with the signal as usual.
#pragma once

#include <cstddef>

namespace rmgs::cuda::emulation {

// Idempotent; also gives the calling OS thread an alternate signal stack, so a fiber's
// stack overflow (its guard page) is reported too.
void install_fault_handler();

// Writes "kernel K, block (..), thread (..)" when a kernel is running (grid.cpp).
bool describe_running_thread(char* buf, std::size_t size);

}  // namespace rmgs::cuda::emulation
