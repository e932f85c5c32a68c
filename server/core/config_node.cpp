#include "core/config_node.hpp"

#include <charconv>
#include <cmath>
#include <sstream>

namespace rmgs::core {
namespace {

std::string line_of(const YAML::Node& n) {
  const YAML::Mark m = n.Mark();
  return m.line >= 0 ? " (line " + std::to_string(m.line + 1) + ")" : "";
}

template <class T>
const char* type_name() {
  if constexpr (std::is_same_v<T, bool>) return "a boolean";
  if constexpr (std::is_same_v<T, std::string>) return "a string";
  if constexpr (std::is_floating_point_v<T>) return "a number";
  if constexpr (std::is_unsigned_v<T>) return "a non-negative integer";
  return "an integer";
}

template <class T>
bool convert_scalar(const YAML::Node& n, T& out) {
  if (!n.IsScalar()) return false;
  try {
    out = n.as<T>();
  } catch (const YAML::Exception&) {
    return false;
  }
  if constexpr (std::is_floating_point_v<T>) return std::isfinite(out);
  if constexpr (std::is_unsigned_v<T>) {
    // yaml-cpp wraps "-1" into a huge unsigned value; refuse a leading minus.
    return n.Scalar().find('-') == std::string::npos;
  }
  return true;
}

template <class T>
struct IsVector : std::false_type {};
template <class T>
struct IsVector<std::vector<T>> : std::true_type {};

}  // namespace

std::string format_number(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof(buf), v);
  return std::string(buf, r.ptr);
}

ConfigNode::ConfigNode(YAML::Node node, std::string file, std::string path,
                       std::shared_ptr<Usage> usage)
    : node_(std::move(node)),
      file_(std::move(file)),
      path_(std::move(path)),
      usage_(std::move(usage)) {}

ConfigNode ConfigNode::load_file(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw ConfigError("config file " + path + ": cannot be opened");
  } catch (const YAML::Exception& e) {
    throw ConfigError("config file " + path + ": not valid YAML: " + e.what());
  }
  if (root.IsNull()) root = YAML::Node(YAML::NodeType::Map);
  if (!root.IsMap()) throw ConfigError("config file " + path + ": the top level must be a mapping");
  return ConfigNode(root, path, "", std::make_shared<Usage>());
}

ConfigNode ConfigNode::from_string(const std::string& yaml, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml);
  } catch (const YAML::Exception& e) {
    throw ConfigError("config " + source + ": not valid YAML: " + e.what());
  }
  if (root.IsNull()) root = YAML::Node(YAML::NodeType::Map);
  if (!root.IsMap()) throw ConfigError("config " + source + ": the top level must be a mapping");
  return ConfigNode(root, source, "", std::make_shared<Usage>());
}

std::string ConfigNode::key_path(const std::string& key) const {
  return path_.empty() ? key : path_ + "." + key;
}

void ConfigNode::fail(const std::string& key, const std::string& what) const {
  std::string where;
  if (has(key)) where = line_of(node_[key]);
  throw ConfigError("config " + file_ + ": key '" + key_path(key) + "'" + where + ": " + what);
}

bool ConfigNode::has(const std::string& key) const {
  return node_.IsMap() && node_[key] && !node_[key].IsNull();
}

YAML::Node ConfigNode::raw(const std::string& key) const {
  if (!has(key)) fail(key, "required but missing");
  usage_->whole.insert(key_path(key));
  return node_[key];
}

ConfigNode ConfigNode::child(const std::string& key) const {
  if (!has(key)) fail(key, "required section is missing");
  YAML::Node n = node_[key];
  if (!n.IsMap()) fail(key, "expected a mapping");
  usage_->children.insert(key_path(key));
  return ConfigNode(n, file_, key_path(key), usage_);
}

std::optional<ConfigNode> ConfigNode::optional_child(const std::string& key) const {
  if (!has(key)) return std::nullopt;
  return child(key);
}

template <class T>
T ConfigNode::get(const std::string& key) const {
  const YAML::Node n = raw(key);
  if constexpr (IsVector<T>::value) {
    using E = typename T::value_type;
    if (!n.IsSequence()) fail(key, std::string("expected a list of ") + type_name<E>() + "s");
    T out;
    for (std::size_t i = 0; i < n.size(); ++i) {
      E e{};
      if (!convert_scalar(n[i], e))
        fail(key, "element " + std::to_string(i) + " is not " + type_name<E>());
      out.push_back(e);
    }
    return out;
  } else {
    T out{};
    if (!convert_scalar(n, out)) {
      const std::string got = n.IsScalar() ? "'" + n.Scalar() + "'" : "a list or mapping";
      fail(key, std::string("expected ") + type_name<T>() + ", got " + got);
    }
    return out;
  }
}

template <class T>
T ConfigNode::get_in_range(const std::string& key, const T& fallback, const T& lo,
                           const T& hi) const {
  const T v = get_or<T>(key, fallback);
  if (v < lo || v > hi) {
    std::ostringstream os;
    os << "value " << v << " is out of range [" << lo << ", " << hi << "]";
    fail(key, os.str());
  }
  return v;
}

std::string ConfigNode::get_choice(const std::string& key, const std::string& fallback,
                                   std::initializer_list<const char*> choices) const {
  const std::string v = get_or<std::string>(key, fallback);
  std::string list;
  for (const char* c : choices) {
    if (v == c) return v;
    list += std::string(list.empty() ? "" : ", ") + c;
  }
  fail(key, "'" + v + "' is not one of: " + list);
}

std::vector<double> ConfigNode::get_fixed_list(const std::string& key, std::size_t n) const {
  auto v = get<std::vector<double>>(key);
  if (v.size() != n)
    fail(key, "expected " + std::to_string(n) + " numbers, got " + std::to_string(v.size()));
  return v;
}

void ConfigNode::collect_unknown(const YAML::Node& node, const std::string& path,
                                 std::vector<std::string>& out) const {
  for (const auto& kv : node) {
    const std::string k = kv.first.as<std::string>();
    const std::string p = path.empty() ? k : path + "." + k;
    if (usage_->whole.count(p)) continue;
    if (usage_->children.count(p) && kv.second.IsMap()) {
      collect_unknown(kv.second, p, out);
      continue;
    }
    out.push_back("'" + p + "'" + line_of(kv.first));
  }
}

void ConfigNode::check_no_unknown_keys() const {
  std::vector<std::string> unknown;
  collect_unknown(node_, path_, unknown);
  if (unknown.empty()) return;
  std::string msg = "config " + file_ + ": unknown key";
  msg += unknown.size() > 1 ? "s " : " ";
  for (std::size_t i = 0; i < unknown.size(); ++i)
    msg += (i ? ", " : "") + unknown[i];
  throw ConfigError(msg);
}

#define RMGS_CONFIG_INSTANTIATE(T)                         \
  template T ConfigNode::get<T>(const std::string&) const; \
  template std::vector<T> ConfigNode::get<std::vector<T>>(const std::string&) const;
RMGS_CONFIG_INSTANTIATE(bool)
RMGS_CONFIG_INSTANTIATE(int)
RMGS_CONFIG_INSTANTIATE(std::int64_t)
RMGS_CONFIG_INSTANTIATE(std::uint32_t)
RMGS_CONFIG_INSTANTIATE(std::uint64_t)
RMGS_CONFIG_INSTANTIATE(double)
RMGS_CONFIG_INSTANTIATE(std::string)
#undef RMGS_CONFIG_INSTANTIATE

#define RMGS_CONFIG_RANGE(T) \
  template T ConfigNode::get_in_range<T>(const std::string&, const T&, const T&, const T&) const;
RMGS_CONFIG_RANGE(int)
RMGS_CONFIG_RANGE(std::int64_t)
RMGS_CONFIG_RANGE(std::uint32_t)
RMGS_CONFIG_RANGE(std::uint64_t)
RMGS_CONFIG_RANGE(double)
#undef RMGS_CONFIG_RANGE

}  // namespace rmgs::core
