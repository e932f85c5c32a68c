#include "core/remote_text.hpp"

#include <cstring>

namespace rmgs::core {
namespace {

bool opens_path(char before) {
  return std::strchr(" \t'\"([{=:,", before) != nullptr;
}

bool ends_path(char c) {
  return std::strchr(" \t\r\n'\")]}", c) != nullptr;
}

}  // namespace

std::string without_paths(std::string_view message) {
  std::string out;
  out.reserve(message.size());
  std::size_t i = 0;
  while (i < message.size()) {
    const char c = message[i];
    if (c == '/' && (i == 0 || opens_path(message[i - 1]))) {
      std::size_t end = i + 1;
      while (end < message.size() && !ends_path(message[end]))
        ++end;
      const std::string_view token = message.substr(i + 1, end - i - 1);
      // A sentence's own punctuation after the path ("... in /x/y.") stays.
      std::size_t tail = token.size();
      while (tail > 0 && std::strchr(".,;:", token[tail - 1]) != nullptr)
        --tail;
      const std::string_view body = token.substr(0, tail);
      if (body.find('/') != std::string_view::npos || body.find('.') != std::string_view::npos) {
        out += "<server path>";
        out.append(token.substr(tail));
        i = end;
        continue;
      }
    }
    out += static_cast<unsigned char>(c) < 0x20 || c == 0x7f ? ' ' : c;
    ++i;
  }
  return out;
}

}  // namespace rmgs::core
