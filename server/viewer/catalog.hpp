// What the viewer shows, seen through two interfaces so the viewer depends on no service
// type (DESIGN.md §3: viewer sits beside storage; service implements these over its
// sessions and the map store, service/viewer_catalog.hpp).
//
// A Catalog lists sessions and stored maps (the JSON objects of web/PROTOCOL.md) and opens
// a MapFeed for one of them. The publisher asks a feed for a snapshot at every publish
// tick, on the publisher's thread, never on the HTTP/WebSocket thread; implementations
// may block briefly (a map actor's snapshot) but must return within about a second.
#pragma once

#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/se3.hpp"
#include "map/gaussians.hpp"

namespace rmgs::viewer {

// A session or a stored map, as a subscribe names it.
struct Target {
  enum class Kind { kSession, kMap };
  Kind kind = Kind::kSession;
  std::string id;
  // "session:ID" / "map:ID": the publisher's key.
  std::string key() const { return (kind == Kind::kSession ? "session:" : "map:") + id; }
  bool operator==(const Target& o) const { return kind == o.kind && id == o.id; }
};

// Pinhole model of the camera, for the frustum (pixels).
struct CameraModel {
  int width = 0, height = 0;
  double fx = 0, fy = 0;
};

struct FeedSnapshot {
  // The map's Gaussians (world frame); null while there is none yet. A feed returns the
  // SAME pointer while the map has not changed (a stored map), so the publisher can skip
  // re-tiling it.
  std::shared_ptr<const map::Gaussians> gaussians;
  std::vector<core::SE3> keyframe_poses;  // T_world_camera, in keyframe id order
  std::optional<core::SE3> current_pose;  // T_world_camera of the latest frame
  std::optional<CameraModel> camera;
  // PROTOCOL.md's status fields known to the feed ("state", "frames", "keyframes",
  // "segments", "gaussians", "loop_closures", "real_time_factor", "sensor_time_s",
  // "optimizer_iterations", "packets_accepted", "packets_rejected", "queues"); the
  // publisher adds "live" and "tiles", each client its "tile_latency_ms".
  nlohmann::json status = nlohmann::json::object();
  bool live = false;  // true while the session is mapping
};

class MapFeed {
 public:
  virtual ~MapFeed() = default;
  // The current state; throws std::runtime_error when it cannot be read (the publisher
  // logs it, keeps the last published state and tries again next tick).
  virtual FeedSnapshot snapshot() = 0;
  virtual bool live() const = 0;
};

// An unknown session or map id (HTTP 404, a WebSocket `error`).
class UnknownTarget : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

class Catalog {
 public:
  virtual ~Catalog() = default;
  // PROTOCOL.md's Session objects, newest first.
  virtual std::vector<nlohmann::json> sessions() = 0;
  // PROTOCOL.md's Map objects, newest first.
  virtual std::vector<nlohmann::json> maps() = 0;
  // One Session object, nullopt when the id is unknown.
  virtual std::optional<nlohmann::json> session(const std::string& id) = 0;
  // What `/` opens: the most recent live session, else the latest stored map, else none.
  virtual std::optional<Target> default_target() = 0;
  // A feed of `target`; throws UnknownTarget for an unknown id.
  virtual std::shared_ptr<MapFeed> open(const Target& target) = 0;
};

}  // namespace rmgs::viewer
