// Exceptions that name what went wrong. Callers at module edges (gRPC, tools) turn them
// into status codes or messages; nothing below catches them silently.
#pragma once

#include <stdexcept>
#include <string>

namespace rmgs::core {

// Bad input from outside: a file, a packet, a message.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A configuration file or value that cannot be used; the message names key and file.
class ConfigError : public InputError {
 public:
  using InputError::InputError;
};

}  // namespace rmgs::core
