// A Catalog of hand-made sessions and maps for the viewer tests: each feed returns what
// the test set last (thread-safe), counts its snapshots, and can be told to fail.
#pragma once

#include <atomic>
#include <map>
#include <mutex>
#include <random>
#include <stdexcept>

#include "viewer/catalog.hpp"

namespace rmgs_viewer_test {

using rmgs::map::Gaussians;
using namespace rmgs::viewer;

class FakeFeed : public MapFeed {
 public:
  explicit FakeFeed(bool live) : live_(live) {}
  void set_map(Gaussians g) {
    std::lock_guard<std::mutex> lock(mutex_);
    snap_.gaussians = std::make_shared<const Gaussians>(std::move(g));
  }
  void set_poses(std::vector<rmgs::core::SE3> keyframes, std::optional<rmgs::core::SE3> current) {
    std::lock_guard<std::mutex> lock(mutex_);
    snap_.keyframe_poses = std::move(keyframes);
    snap_.current_pose = current;
    snap_.camera = CameraModel{640, 480, 500, 500};
  }
  void set_failing(bool f) { failing_ = f; }
  FeedSnapshot snapshot() override {
    if (failing_) throw std::runtime_error("the fake feed fails");
    std::lock_guard<std::mutex> lock(mutex_);
    FeedSnapshot s = snap_;
    s.status = {{"state", "tracking"}, {"frames", ++snapshots_}};
    s.live = live_;
    return s;
  }
  bool live() const override { return live_; }
  int snapshots() const { return snapshots_; }

 private:
  const bool live_;
  std::mutex mutex_;
  FeedSnapshot snap_;
  std::atomic<bool> failing_{false};
  std::atomic<int> snapshots_{0};
};

class FakeCatalog : public Catalog {
 public:
  std::map<std::string, std::shared_ptr<FakeFeed>> session_feeds, map_feeds;

  std::vector<nlohmann::json> sessions() override {
    std::vector<nlohmann::json> out;
    for (const auto& [id, f] : session_feeds)
      out.push_back({{"id", id}, {"live", f->live()}});
    return out;
  }
  std::vector<nlohmann::json> maps() override {
    std::vector<nlohmann::json> out;
    for (const auto& [id, f] : map_feeds)
      out.push_back({{"id", id}});
    return out;
  }
  std::optional<nlohmann::json> session(const std::string& id) override {
    if (!session_feeds.count(id)) return std::nullopt;
    return nlohmann::json{{"id", id}, {"live", session_feeds[id]->live()}};
  }
  std::optional<Target> default_target() override {
    for (const auto& [id, f] : session_feeds)
      if (f->live()) return Target{Target::Kind::kSession, id};
    if (!map_feeds.empty()) return Target{Target::Kind::kMap, map_feeds.begin()->first};
    return std::nullopt;
  }
  std::shared_ptr<MapFeed> open(const Target& t) override {
    auto& feeds = t.kind == Target::Kind::kSession ? session_feeds : map_feeds;
    const auto it = feeds.find(t.id);
    if (it == feeds.end()) throw UnknownTarget("unknown " + t.key());
    return it->second;
  }
};

// `per_tile` Gaussians in each of the tiles (i, 0, 0), i < tiles, of size `s`.
inline Gaussians gaussians_in_tiles(int tiles, int per_tile, float s, unsigned seed = 1) {
  Gaussians g(1);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.05f, 0.95f);
  for (int t = 0; t < tiles; ++t)
    for (int i = 0; i < per_tile; ++i)
      g.push_back(Eigen::Vector3f((t + u(rng)) * s, u(rng) * s, u(rng) * s),
                  Eigen::Vector3f(-3, -3.5f, -4), Eigen::Vector4f(1, 0, 0, 0), 1.0f,
                  std::vector<float>(12, 0.1f));
  return g;
}

}  // namespace rmgs_viewer_test
