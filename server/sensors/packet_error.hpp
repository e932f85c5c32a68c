// Why a sensor packet was rejected. The session counts rejections by reason() (a short,
// stable category such as "lidar: bad stride") and logs what() (the full detail).
#pragma once

#include <string>

#include "core/error.hpp"

namespace rmgs::sensors {

class PacketError : public core::InputError {
 public:
  PacketError(std::string reason, const std::string& detail)
      : core::InputError(reason + ": " + detail), reason_(std::move(reason)) {}
  const std::string& reason() const { return reason_; }

 private:
  std::string reason_;
};

}  // namespace rmgs::sensors
