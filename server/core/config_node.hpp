// Typed reading of YAML configuration with validation at load time (DESIGN.md §4).
// Every error is a ConfigError whose message names the file, the dotted key path and,
// where known, the line. After reading a section, call check_no_unknown_keys() so a
// misspelt key is an error instead of a silently ignored setting.
#pragma once

#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <initializer_list>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "core/error.hpp"

namespace rmgs::core {

// The shortest decimal text that reads back to exactly `v` (0.02326, not
// 0.023259999999999999), for writing YAML that people read and programs load losslessly.
std::string format_number(double v);

class ConfigNode {
 public:
  // Throws ConfigError when the file is missing or not valid YAML.
  static ConfigNode load_file(const std::string& path);
  // `source` names the text in messages (e.g. "<embedded defaults>").
  static ConfigNode from_string(const std::string& yaml, const std::string& source);

  bool has(const std::string& key) const;
  // A required mapping.
  ConfigNode child(const std::string& key) const;
  std::optional<ConfigNode> optional_child(const std::string& key) const;

  // Required scalar (bool, int, int64_t, uint32_t, double, std::string) or a sequence of
  // them (std::vector<...>). Doubles must be finite.
  template <class T>
  T get(const std::string& key) const;
  template <class T>
  T get_or(const std::string& key, const T& fallback) const {
    return has(key) ? get<T>(key) : fallback;
  }
  // A number in [lo, hi]; `fallback` when absent.
  template <class T>
  T get_in_range(const std::string& key, const T& fallback, const T& lo, const T& hi) const;
  // A string from a fixed set; `fallback` when absent.
  std::string get_choice(const std::string& key, const std::string& fallback,
                         std::initializer_list<const char*> choices) const;
  // A fixed-length list of finite numbers.
  std::vector<double> get_fixed_list(const std::string& key, std::size_t n) const;

  // Throws ConfigError naming every key under this node that was never read.
  void check_no_unknown_keys() const;

  [[noreturn]] void fail(const std::string& key, const std::string& what) const;
  std::string key_path(const std::string& key) const;
  const std::string& file() const { return file_; }
  const YAML::Node& yaml() const { return node_; }

 private:
  struct Usage {
    std::set<std::string> whole;     // values read entirely
    std::set<std::string> children;  // mappings descended into
  };
  ConfigNode(YAML::Node node, std::string file, std::string path, std::shared_ptr<Usage> usage);
  YAML::Node raw(const std::string& key) const;
  void collect_unknown(const YAML::Node& node, const std::string& path,
                       std::vector<std::string>& out) const;

  YAML::Node node_;
  std::string file_;
  std::string path_;
  std::shared_ptr<Usage> usage_;
};

}  // namespace rmgs::core
