// Helpers for the table-driven configuration-key tests (one per config section): each key,
// set to a value other than its default, must change its typed field and what the
// consumer is built with; and every key of the shipped file must be in the table.
#pragma once

#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace rmgs_config_test {

// Sets parts[i..] under `node` (YAML nodes are references into their document).
inline void set_path(YAML::Node node, const std::vector<std::string>& parts, std::size_t i,
                     const YAML::Node& value) {
  if (i + 1 == parts.size()) {
    node[parts[i]] = value;
    return;
  }
  if (!node[parts[i]] || !node[parts[i]].IsMap()) node[parts[i]] = YAML::Node(YAML::NodeType::Map);
  set_path(node[parts[i]], parts, i + 1, value);
}

// `base` (YAML text) with the value at the dotted key path `key` ("a.b.c") replaced by
// `value` (YAML text: a scalar, a flow list or a flow map); missing maps are created.
inline std::string with_key(const std::string& base, const std::string& key,
                            const std::string& value) {
  YAML::Node root = YAML::Load(base.empty() ? "{}" : base);
  std::vector<std::string> parts;
  std::stringstream path(key);
  for (std::string part; std::getline(path, part, '.');)
    parts.push_back(part);
  set_path(root, parts, 0, YAML::Load(value));
  YAML::Emitter out;
  out << root;
  return std::string(out.c_str()) + "\n";
}

// The dotted path of every leaf of `node` (a sequence counts as one leaf), under `prefix`.
inline void collect_leaf_keys(const YAML::Node& node, const std::string& prefix,
                              std::set<std::string>* out) {
  if (!node.IsMap()) {
    out->insert(prefix);
    return;
  }
  for (const auto& kv : node)
    collect_leaf_keys(
        kv.second,
        prefix.empty() ? kv.first.as<std::string>() : prefix + "." + kv.first.as<std::string>(),
        out);
}

// Every leaf key path of the YAML file at `path` under its mapping `section` ("" = root).
inline std::set<std::string> leaf_keys(const std::string& path, const std::string& section = "") {
  YAML::Node n = YAML::LoadFile(path);
  if (!section.empty()) n = n[section];
  std::set<std::string> keys;
  collect_leaf_keys(n, "", &keys);
  return keys;
}

// The text of the file at `path` (a shipped config), empty when it cannot be read.
inline std::string read_file(const std::string& path) {
  std::ifstream f(path);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

// The shipped file as another tool writes it: PyYAML's safe_dump (block style, its own
// quoting and number forms; Debian's python3-yaml, installed by deploy/setup.sh). Empty when
// Debian's interpreter cannot import yaml.
inline std::string pyyaml_rewrite(const std::string& path) {
  const std::string out = (std::filesystem::temp_directory_path() /
                           ("rmgs_pyyaml_" + std::to_string(::getpid()) + ".yaml"))
                              .string();
  const std::string cmd =
      "/usr/bin/python3 -c 'import sys, yaml; yaml.safe_dump(yaml.safe_load(open(sys.argv[1])), "
      "open(sys.argv[2], \"w\"))' " +
      path + " " + out + " 2>/dev/null";
  if (std::system(cmd.c_str()) != 0) return "";
  const std::string text = read_file(out);
  std::filesystem::remove(out);
  return text;
}

}  // namespace rmgs_config_test
