#include "bag/bag_reader.hpp"

#include <rosbag/view.h>

#include <algorithm>
#include <map>
#include <set>
#include <variant>
#include <vector>

#include "bag/bag_open.hpp"
#include "bag/message_conversion.hpp"
#include "core/error.hpp"
#include "core/log.hpp"

namespace rmgs::bag {
namespace {

enum class Sensor { kLidar, kImu, kCamera };

const char* sensor_name(Sensor s) {
  switch (s) {
    case Sensor::kLidar:
      return "lidar";
    case Sensor::kImu:
      return "imu";
    case Sensor::kCamera:
      break;
  }
  return "camera";
}

struct TypeSpec {
  const char* type;
  const char* md5;
};

template <class M>
TypeSpec spec() {
  return {ros::message_traits::DataType<M>::value(), ros::message_traits::MD5Sum<M>::value()};
}

// Livox ROS Driver 2 publishes the same CustomMsg under its own package name.
TypeSpec driver2_spec() {
  return {kCustomMsg2Type, ros::message_traits::MD5Sum<livox_ros_driver::CustomMsg>::value()};
}

std::vector<TypeSpec> supported_types(Sensor s) {
  switch (s) {
    case Sensor::kLidar:
      return {spec<livox_ros_driver::CustomMsg>(), driver2_spec(),
              spec<sensor_msgs::PointCloud2>()};
    case Sensor::kImu:
      return {spec<sensor_msgs::Imu>()};
    case Sensor::kCamera:
      break;
  }
  return {spec<sensor_msgs::Image>(), spec<sensor_msgs::CompressedImage>()};
}

template <class M>
boost::shared_ptr<M> instantiate(const rosbag::MessageInstance& m) {
  auto p = m.instantiate<M>();
  if (!p) throw core::InputError("the message is not a " + m.getDataType() + " with our MD5");
  return p;
}

// A decoded packet waiting in the reorder window.
struct Pending {
  core::TimeNs stamp;
  std::uint64_t sequence;  // record order, to keep ties stable
  sensors::SensorPacket packet;
};

struct LaterFirst {
  bool operator()(const Pending& a, const Pending& b) const {
    return a.stamp != b.stamp ? a.stamp > b.stamp : a.sequence > b.sequence;
  }
};

}  // namespace

struct BagReader::Impl {
  std::string path;
  DatasetConfig dataset;
  rosbag::Bag bag;
  std::map<std::string, Sensor> sensor_of_topic;
  std::map<std::string, std::size_t> next_index;  // per topic, for error messages
  std::unique_ptr<rosbag::View> view;
  rosbag::View::iterator it;
  std::size_t count = 0;
  core::TimeNs start = 0, end = 0;
  std::vector<Pending> window;  // a min-heap on (stamp, sequence)
  std::uint64_t sequence = 0;
  core::TimeNs last_record_time = 0;
  std::size_t images_yielded = 0;     // for DatasetConfig::held_out_every
  std::size_t held_out_marked = 0;    // images marked held out, by either rule
  std::size_t held_out_by_stamp = 0;  // of which by DatasetConfig::held_out_stamps
  bool end_checked = false;

  // Marks an image about to be yielded as held out per the dataset's evaluation rules.
  void mark_held_out(sensors::SensorPacket& p) {
    auto* img = std::get_if<sensors::CameraImage>(&p);
    if (!img) return;
    const std::size_t i = images_yielded++;
    const auto& stamps = dataset.held_out_stamps;
    const bool by_stamp = std::binary_search(stamps.begin(), stamps.end(), img->stamp);
    const int every = dataset.held_out_every;
    const bool by_index = every > 0 && (i + 1) % static_cast<std::size_t>(every) == 0;
    if (by_stamp) ++held_out_by_stamp;
    if (by_stamp || by_index) {
      img->held_out = true;
      ++held_out_marked;
    }
  }

  // Once, at the end of the stream: held-out stamps that matched no image are worth a word.
  void check_at_end() {
    if (end_checked) return;
    end_checked = true;
    if (!dataset.held_out_stamps.empty() && held_out_by_stamp == 0)
      spdlog::warn("{}: none of the {} held-out stamps in {} matches an image stamp ({} images)",
                   path, dataset.held_out_stamps.size(),
                   dataset.held_out_stamps_path.empty() ? std::string("the dataset config")
                                                        : dataset.held_out_stamps_path,
                   images_yielded);
  }

  // Every connection on the topic must have a supported (and the configured) type and the
  // MD5 sum our definition of that type has.
  void check_topic(const std::vector<const rosbag::ConnectionInfo*>& connections,
                   const std::string& topic, Sensor sensor, const std::string& wanted_type) {
    const std::string what = std::string(sensor_name(sensor)) + " topic '" + topic + "'";
    bool found = false;
    for (const auto* c : connections) {
      if (c->topic != topic) continue;
      found = true;
      const TypeSpec* match = nullptr;
      const auto types = supported_types(sensor);
      std::string names;
      for (const auto& t : types) {
        if (c->datatype == t.type) match = &t;
        names += (names.empty() ? "" : ", ") + std::string(t.type);
      }
      if (!match)
        throw core::InputError(detail::bag_prefix(path) + what + " has type " + c->datatype +
                               ", which is not supported for " + sensor_name(sensor) + " data" +
                               " (supported: " + names + ")");
      if (wanted_type != "auto" && wanted_type != c->datatype)
        throw core::InputError(detail::bag_prefix(path) + what + " has type " + c->datatype +
                               " but the dataset config says " + wanted_type);
      if (c->md5sum != match->md5 && c->md5sum != "*")
        throw core::InputError(detail::bag_prefix(path) + what + " (" + c->datatype + ") has MD5 " +
                               c->md5sum + ", expected " + match->md5 +
                               ": the message definition differs from ours");
    }
    if (!found) {
      std::set<std::string> present;
      for (const auto* c : connections)
        present.insert(c->topic);
      std::string list;
      for (const auto& t : present)
        list += (list.empty() ? "" : ", ") + t;
      throw core::InputError(detail::bag_prefix(path) + what + " of dataset '" + dataset.name +
                             "' is not in the bag (topics: " + list + ")");
    }
    sensor_of_topic[topic] = sensor;
  }

  sensors::SensorPacket decode(const rosbag::MessageInstance& m, Sensor sensor) const {
    switch (sensor) {
      case Sensor::kLidar:
        if (m.getDataType() == kCustomMsgType || m.getDataType() == kCustomMsg2Type)
          return detail::scan_from_ros(*instantiate<livox_ros_driver::CustomMsg>(m));
        return detail::scan_from_ros(*instantiate<sensor_msgs::PointCloud2>(m),
                                     dataset.pointcloud_time_field, dataset.pointcloud_time_unit);
      case Sensor::kImu:
        return detail::imu_from_ros(*instantiate<sensor_msgs::Imu>(m), dataset.imu_accel_unit);
      case Sensor::kCamera:
        break;
    }
    if (m.getDataType() == kImageType)
      return detail::image_from_ros(*instantiate<sensor_msgs::Image>(m));
    return detail::image_from_ros(*instantiate<sensor_msgs::CompressedImage>(m));
  }
};

BagReader::BagReader(const std::string& path, const DatasetConfig& dataset)
    : impl_(std::make_unique<Impl>()) {
  Impl& d = *impl_;
  d.path = path;
  d.dataset = dataset;
  // Sorted and unique for the lookup (load_dataset_config gives them so; a caller may not).
  auto& stamps = d.dataset.held_out_stamps;
  std::sort(stamps.begin(), stamps.end());
  stamps.erase(std::unique(stamps.begin(), stamps.end()), stamps.end());
  detail::open_for_reading(d.bag, path);
  rosbag::View all(d.bag);
  const auto connections = all.getConnections();
  std::vector<std::string> topics;
  const std::pair<const std::string*, Sensor> wanted[] = {{&dataset.lidar_topic, Sensor::kLidar},
                                                          {&dataset.imu_topic, Sensor::kImu},
                                                          {&dataset.camera_topic, Sensor::kCamera}};
  for (const auto& [topic, sensor] : wanted) {
    if (topic->empty()) continue;
    const std::string& type = sensor == Sensor::kLidar ? dataset.lidar_type
                              : sensor == Sensor::kImu ? dataset.imu_type
                                                       : dataset.camera_type;
    d.check_topic(connections, *topic, sensor, type);
    topics.push_back(*topic);
  }
  if (topics.empty())
    throw core::InputError(detail::bag_prefix(path) + "the dataset config selects no topic");
  d.view = std::make_unique<rosbag::View>(d.bag, rosbag::TopicQuery(topics));
  d.count = d.view->size();
  if (d.count > 0) {
    d.start = detail::to_ns(d.view->getBeginTime());
    d.end = detail::to_ns(d.view->getEndTime());
  }
  d.it = d.view->begin();
}

BagReader::~BagReader() = default;

std::optional<sensors::SensorPacket> BagReader::next() {
  Impl& d = *impl_;
  const core::TimeNs window = core::from_seconds(d.dataset.reorder_window_s);
  for (;;) {
    const bool exhausted = d.it == d.view->end();
    if (!d.window.empty() && (exhausted || d.window.front().stamp + window <= d.last_record_time)) {
      std::pop_heap(d.window.begin(), d.window.end(), LaterFirst{});
      sensors::SensorPacket p = std::move(d.window.back().packet);
      d.window.pop_back();
      d.mark_held_out(p);
      return p;
    }
    if (exhausted) {
      d.check_at_end();
      return std::nullopt;
    }
    // Step past the message first, so that after a bad one the caller may go on reading.
    const rosbag::MessageInstance m = *d.it;
    ++d.it;
    d.last_record_time = detail::to_ns(m.getTime());
    const std::string& topic = m.getTopic();
    const std::size_t index = d.next_index[topic]++;
    try {
      sensors::SensorPacket p = d.decode(m, d.sensor_of_topic.at(topic));
      const core::TimeNs stamp = sensors::packet_stamp(p);
      d.window.push_back({stamp, d.sequence++, std::move(p)});
      std::push_heap(d.window.begin(), d.window.end(), LaterFirst{});
    } catch (const std::exception& e) {
      throw core::InputError(detail::bag_prefix(d.path) + "message " + std::to_string(index) +
                             " on " + topic + " (" + m.getDataType() + ", bag time " +
                             std::to_string(d.last_record_time) +
                             " ns) cannot be decoded: " + e.what());
    }
  }
}

core::TimeNs BagReader::start_stamp() const {
  return impl_->start;
}
core::TimeNs BagReader::end_stamp() const {
  return impl_->end;
}
std::size_t BagReader::message_count() const {
  return impl_->count;
}
std::size_t BagReader::held_out_images() const {
  return impl_->held_out_marked;
}

}  // namespace rmgs::bag
