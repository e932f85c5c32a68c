#include "cuda/emulation/memory.hpp"

#include <sys/mman.h>
#include <unistd.h>

#include <cstdint>
#include <cstring>
#include <map>

namespace rmgs::cuda::emulation {
namespace {

struct Allocation {
  char* map_base;        // the mapping: payload pages, then one guard page
  std::size_t map_size;  // bytes
  std::size_t payload_pages;
  std::size_t bytes;  // as asked; the buffer starts at key, ends 16-byte aligned at the guard
};

std::size_t page_size() {
  static const std::size_t p = std::size_t(sysconf(_SC_PAGESIZE));
  return p;
}

// Keyed by the buffer's first byte.
std::map<std::uintptr_t, Allocation>& table() {
  static std::map<std::uintptr_t, Allocation> t;
  return t;
}
int g_access_depth = 0;

void protect(const Allocation& a, bool open) {
  mprotect(a.map_base, a.payload_pages, open ? PROT_READ | PROT_WRITE : PROT_NONE);
}

// The allocation holding ptr, or null.
const Allocation* find(const void* ptr, std::uintptr_t* start) {
  const auto p = reinterpret_cast<std::uintptr_t>(ptr);
  auto& t = table();
  auto it = t.upper_bound(p);
  if (it == t.begin()) return nullptr;
  --it;
  if (p >= it->first + it->second.bytes) return nullptr;
  if (start) *start = it->first;
  return &it->second;
}

}  // namespace

std::recursive_mutex& runtime_mutex() {
  static std::recursive_mutex m;
  return m;
}

void* device_allocate(std::size_t bytes) {
  const std::size_t page = page_size();
  const std::size_t rounded = (bytes + 15) / 16 * 16;
  const std::size_t payload = (rounded + page - 1) / page * page;
  void* base =
      mmap(nullptr, payload + page, PROT_NONE, MAP_PRIVATE | MAP_ANONYMOUS | MAP_NORESERVE, -1, 0);
  if (base == MAP_FAILED) return nullptr;
  char* b = static_cast<char*>(base);
  Allocation a{b, payload + page, payload, bytes};
  char* ptr = b + payload - rounded;
  // cudaMalloc's contents are undefined (on a GPU often a previous user's data): all-ones
  // bytes make a read before the first write visible (NaN floats, out-of-range indices).
  protect(a, true);
  std::memset(ptr, 0xff, rounded);
  if (g_access_depth == 0) protect(a, false);
  table().emplace(reinterpret_cast<std::uintptr_t>(ptr), a);
  return ptr;
}

bool device_free(void* ptr) {
  auto& t = table();
  const auto it = t.find(reinterpret_cast<std::uintptr_t>(ptr));
  if (it == t.end()) return false;
  munmap(it->second.map_base, it->second.map_size);
  t.erase(it);
  return true;
}

bool is_device_pointer(const void* ptr) {
  return find(ptr, nullptr) != nullptr;
}

std::string check_device_range(const void* ptr, std::size_t bytes, const char* what) {
  if (bytes == 0) return "";  // nothing is accessed
  std::uintptr_t start = 0;
  const Allocation* a = find(ptr, &start);
  if (!a) return std::string(what) + " is not device memory";
  const std::size_t offset = reinterpret_cast<std::uintptr_t>(ptr) - start;
  if (offset + bytes > a->bytes)
    return std::string(what) + " runs " + std::to_string(offset + bytes - a->bytes) +
           " bytes past its allocation of " + std::to_string(a->bytes);
  return "";
}

DeviceAccess::DeviceAccess() {
  if (g_access_depth++ == 0)
    for (const auto& [p, a] : table())
      protect(a, true);
}

DeviceAccess::~DeviceAccess() {
  if (--g_access_depth == 0)
    for (const auto& [p, a] : table())
      protect(a, false);
}

}  // namespace rmgs::cuda::emulation
