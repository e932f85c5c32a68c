#include "service/loop_trials.hpp"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "core/error.hpp"
#include "loop/registration_io.hpp"
#include "storage/gaussian_ply.hpp"

namespace rmgs::service {
namespace {

namespace fs = std::filesystem;

std::string stem_of(const std::string& dir, std::size_t index) {
  char name[32];
  std::snprintf(name, sizeof name, "trial_%05zu", index);
  return (fs::path(dir) / name).string();
}

// "trial_00012.txt" -> "trial_00012".
std::string stem_of(const std::string& txt_path) {
  return txt_path.substr(0, txt_path.size() - 4);
}

using Fields = std::map<std::string, std::string>;  // key -> the rest of its line

Fields read_fields(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw core::InputError(path + ": cannot open the file");
  Fields f;
  std::string line;
  while (std::getline(in, line)) {
    const auto space = line.find(' ');
    if (space != std::string::npos) f[line.substr(0, space)] = line.substr(space + 1);
  }
  return f;
}

const std::string& field(const Fields& f, const std::string& key, const std::string& path) {
  const auto it = f.find(key);
  if (it == f.end()) throw core::InputError(path + ": no '" + key + "' line");
  return it->second;
}

template <class T>
T number(const Fields& f, const std::string& key, const std::string& path) {
  std::istringstream in(field(f, key, path));
  T v{};
  if (!(in >> v)) throw core::InputError(path + ": '" + key + "' is not a number");
  return v;
}

}  // namespace

void write_loop_trial(const std::string& dir, std::size_t index, const loop::LoopTrial& t) {
  fs::create_directories(dir);
  const std::string stem = stem_of(dir, index);
  storage::write_gaussian_ply(stem + "_source.ply", t.source);
  storage::write_gaussian_ply(stem + "_target.ply", t.target);
  std::ofstream out(stem + ".txt");
  out << "from " << t.from << "\nto " << t.to << "\nfrom_stamp_ns " << t.from_stamp
      << "\nto_stamp_ns " << t.to_stamp << "\nT_world_from "
      << loop::format_transform_row_major(t.T_world_from) << "\nT_world_to "
      << loop::format_transform_row_major(t.T_world_to) << "\nto_stored_map "
      << int(t.to_stored_map) << "\ncoarse_first " << int(t.coarse_first) << "\npath_m " << t.path_m
      << "\n";
  if (!out.flush()) throw core::InputError(stem + ".txt: cannot write the file");
}

std::vector<std::string> list_loop_trials(const std::string& dir) {
  std::vector<std::string> out;
  if (!fs::is_directory(dir)) return out;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (name.rfind("trial_", 0) == 0 && e.path().extension() == ".txt")
      out.push_back(e.path().string());
  }
  std::sort(out.begin(), out.end());  // zero-padded: name order is index order
  return out;
}

loop::LoopTrial read_loop_trial(const std::string& path) {
  const Fields f = read_fields(path);
  loop::LoopTrial t;
  t.from = number<std::uint64_t>(f, "from", path);
  t.to = number<std::uint64_t>(f, "to", path);
  t.from_stamp = number<core::TimeNs>(f, "from_stamp_ns", path);
  t.to_stamp = number<core::TimeNs>(f, "to_stamp_ns", path);
  t.T_world_from = loop::parse_transform(field(f, "T_world_from", path), path);
  t.T_world_to = loop::parse_transform(field(f, "T_world_to", path), path);
  t.to_stored_map = number<int>(f, "to_stored_map", path) != 0;
  t.coarse_first = number<int>(f, "coarse_first", path) != 0;
  t.path_m = number<double>(f, "path_m", path);
  t.source = storage::read_gaussian_ply(stem_of(path) + "_source.ply");
  t.target = storage::read_gaussian_ply(stem_of(path) + "_target.ply");
  return t;
}

}  // namespace rmgs::service
