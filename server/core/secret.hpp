// Comparing a presented secret (a bearer token) with the expected one.
#pragma once

#include <cstdint>
#include <string_view>

namespace rmgs::core {

// Whether `presented` equals `expected`, in time that depends on their lengths only, not on
// where they first differ (so a client cannot find the token a byte at a time by timing).
inline bool equal_secret(std::string_view presented, std::string_view expected) {
  unsigned char diff = presented.size() == expected.size() ? 0 : 1;
  for (std::size_t i = 0; i < presented.size(); ++i)
    diff |= std::uint8_t(presented[i]) ^ std::uint8_t(i < expected.size() ? expected[i] : 0);
  return diff == 0;
}

}  // namespace rmgs::core
