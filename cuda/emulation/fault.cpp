#include "cuda/emulation/fault.hpp"

#include <signal.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <memory>
#include <mutex>

#include "cuda/emulation/memory.hpp"

namespace rmgs::cuda::emulation {
namespace {

void on_fault(int sig, siginfo_t* info, void*) {
  // Not async-signal-safe in the strict sense (snprintf, the allocation table): the process
  // is about to die, and the report is worth more than that risk.
  char where[256];
  if (!describe_running_thread(where, sizeof where))
    std::snprintf(where, sizeof where, "host code (%s)",
                  is_device_pointer(info->si_addr)
                      ? "a device pointer dereferenced outside a kernel, copy or CUB call"
                      : "not device memory");
  char msg[512];
  const int n = std::snprintf(msg, sizeof msg,
                              "RMGS CUDA emulation: invalid memory access (%s) at %p in %s\n",
                              sig == SIGBUS ? "SIGBUS" : "SIGSEGV", info->si_addr, where);
  if (n > 0) {
    const ssize_t ignored = write(STDERR_FILENO, msg, std::size_t(n) < sizeof msg ? n : sizeof msg);
    (void)ignored;
  }
  signal(sig, SIG_DFL);  // returning re-executes the access, which now kills the process
}

}  // namespace

void install_fault_handler() {
  // Per OS thread that runs emulated work; kept for the thread's lifetime (the kernel may
  // reinstall it until then), so a thread_local owner frees it at thread exit.
  constexpr std::size_t kAltStack = 64 * 1024;
  thread_local std::unique_ptr<char[]> alt;
  if (!alt) {
    alt.reset(new char[kAltStack]);
    stack_t ss{};
    ss.ss_sp = alt.get();
    ss.ss_size = kAltStack;
    sigaltstack(&ss, nullptr);
  }
  static std::once_flag once;
  std::call_once(once, [] {
    struct sigaction sa {};
    sa.sa_sigaction = on_fault;
    sa.sa_flags = SA_SIGINFO | SA_ONSTACK;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGSEGV, &sa, nullptr);
    sigaction(SIGBUS, &sa, nullptr);
  });
}

}  // namespace rmgs::cuda::emulation
