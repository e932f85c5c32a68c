// viewer::Publisher (DESIGN.md §1, §7): for every target someone is subscribed to, a
// publish tick every `publish_period_s` takes the feed's snapshot, re-tiles it
// (tiled_map.hpp), encodes the trajectory and gathers the status, and publishes the
// result as one immutable PublishedState. Clients read the latest state whenever they
// pick a frame, so they always send the newest version of anything, and nothing here ever
// waits for a client.
//
// Threads: one publisher thread does every snapshot and every encoding; subscribe() and
// Topic::latest() may be called from any thread (the HTTP/WebSocket thread) and never block
// on a snapshot.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>

#include "viewer/catalog.hpp"
#include "viewer/tiled_map.hpp"
#include "viewer/viewer_config.hpp"

namespace rmgs::viewer {

// One tick's outcome for a target. Generations increase by one when their content changes.
struct PublishedState {
  std::uint64_t tick = 0;  // 1 for the first
  std::shared_ptr<const TileTable> tiles;
  std::size_t live_tiles = 0;
  TileFrame trajectory;  // encoded 0x02 frame
  std::uint64_t trajectory_generation = 0;
  nlohmann::json status;  // PROTOCOL.md's status without tile_latency_ms
  std::uint64_t status_generation = 0;
  std::optional<Eigen::Vector3f> focus;  // current camera position: nearest tiles first
  bool live = false;
  bool sh1 = false;  // whether tiles carry SH degree 1
};

// A subscribed target; held by its clients (shared_ptr), published while held.
class Topic {
 public:
  explicit Topic(Target target) : target_(std::move(target)) {}
  const Target& target() const { return target_; }
  // The latest state; null until the first tick.
  std::shared_ptr<const PublishedState> latest() const;

 private:
  friend class Publisher;
  Target target_;
  mutable std::mutex mutex_;
  std::shared_ptr<const PublishedState> latest_;
  // Publisher thread only:
  std::shared_ptr<MapFeed> feed_;
  std::unique_ptr<TiledMap> tiles_;
  std::shared_ptr<const map::Gaussians> last_gaussians_;
  std::vector<std::uint8_t> last_trajectory_;
  std::string last_status_;
  std::uint64_t ticks_ = 0, trajectory_generation_ = 0, status_generation_ = 0;
  Clock::time_point next_due_{};
};

class Publisher {
 public:
  // Keeps a reference to `catalog`, which must outlive the publisher. Throws
  // std::invalid_argument for a bad config (tile size, period).
  Publisher(Catalog& catalog, const ViewerConfig& config);
  ~Publisher();  // stop()
  Publisher(const Publisher&) = delete;
  Publisher& operator=(const Publisher&) = delete;

  // The publisher thread; start() is a no-op while it runs, stop() joins it.
  void start();
  void stop();

  // The topic of `target`, shared with other subscribers of the same target; its first
  // tick runs as soon as the thread gets to it. Throws UnknownTarget (from the catalog).
  std::shared_ptr<Topic> subscribe(const Target& target);
  // Called on the publisher thread after each tick of any topic (e.g. to wake clients).
  // Set before start().
  void set_on_publish(std::function<void()> f) { on_publish_ = std::move(f); }

  // One tick of every subscribed topic that is due (all of them when `force`), on the
  // caller's thread; for tests and for the thread itself. Returns how many ticked.
  std::size_t tick(bool force = false);

  const ViewerConfig& config() const { return config_; }

 private:
  void run();
  void tick_topic(Topic& t, Clock::time_point now);

  Catalog& catalog_;
  const ViewerConfig config_;
  std::function<void()> on_publish_;
  std::mutex mutex_;  // topics_, stop_, wake_
  std::condition_variable cv_;
  std::map<std::string, std::weak_ptr<Topic>> topics_;
  bool stop_ = false, wake_ = false;
  std::mutex tick_mutex_;  // one tick at a time (thread or a test)
  std::thread thread_;
};

}  // namespace rmgs::viewer
