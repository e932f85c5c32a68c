#include "bag/bag_info.hpp"

#include <rosbag/view.h>

#include <cstdio>
#include <filesystem>
#include <set>

#include "bag/bag_open.hpp"
#include "bag/message_conversion.hpp"

namespace rmgs::bag {
namespace {

std::string format_time(core::TimeNs t) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6f", static_cast<double>(t) * 1e-9);
  return buf;
}

}  // namespace

BagInfo read_bag_info(const std::string& path) {
  rosbag::Bag bag;
  detail::open_for_reading(bag, path);
  BagInfo info;
  info.path = path;
  info.size_bytes = std::filesystem::file_size(path);
  info.version = bag.getMajorVersion() * 100 + bag.getMinorVersion();
  rosbag::View all(bag);
  info.messages = all.size();
  if (info.messages > 0) {
    info.start = detail::to_ns(all.getBeginTime());
    info.end = detail::to_ns(all.getEndTime());
  }
  std::set<std::string> names;
  for (const auto* c : all.getConnections())
    names.insert(c->topic);
  for (const auto& name : names) {
    rosbag::View v(bag, rosbag::TopicQuery(name));
    TopicInfo t;
    t.topic = name;
    for (const auto* c : v.getConnections()) {
      // Several connections of one topic normally share the type; list any that differ.
      if (t.type.find(c->datatype) == std::string::npos)
        t.type += (t.type.empty() ? "" : ", ") + c->datatype;
      if (t.md5.find(c->md5sum) == std::string::npos)
        t.md5 += (t.md5.empty() ? "" : ", ") + c->md5sum;
    }
    t.messages = v.size();
    if (t.messages > 0) {
      t.first = detail::to_ns(v.getBeginTime());
      t.last = detail::to_ns(v.getEndTime());
    }
    if (t.messages > 1 && t.last > t.first)
      t.rate_hz =
          static_cast<double>(t.messages - 1) / (static_cast<double>(t.last - t.first) * 1e-9);
    info.topics.push_back(std::move(t));
  }
  return info;
}

std::string format_bag_info(const BagInfo& info) {
  std::string out;
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "path:      %s\nversion:   %u.%u\nsize:      %.1f KiB\nduration:  %.3f s\n"
                "start:     %s\nend:       %s\nmessages:  %zu\n",
                info.path.c_str(), info.version / 100, info.version % 100,
                static_cast<double>(info.size_bytes) / 1024.0,
                static_cast<double>(info.end - info.start) * 1e-9, format_time(info.start).c_str(),
                format_time(info.end).c_str(), info.messages);
  out += buf;
  out += "topics:\n";
  for (const auto& t : info.topics) {
    std::snprintf(buf, sizeof buf, "  %-40s %8zu msgs  %9.2f Hz  %s  [%s]\n", t.topic.c_str(),
                  t.messages, t.rate_hz, t.type.c_str(), t.md5.c_str());
    out += buf;
  }
  return out;
}

}  // namespace rmgs::bag
