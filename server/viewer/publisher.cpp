#include "viewer/publisher.hpp"

#include <cmath>
#include <stdexcept>
#include <vector>

#include "core/log.hpp"
#include "core/remote_text.hpp"
#include "viewer/frames.hpp"

namespace rmgs::viewer {

std::shared_ptr<const PublishedState> Topic::latest() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return latest_;
}

Publisher::Publisher(Catalog& catalog, const ViewerConfig& config)
    : catalog_(catalog), config_(config) {
  if (!(std::isfinite(config.publish_period_s) && config.publish_period_s > 0))
    throw std::invalid_argument("viewer publish period must be positive");
  TiledMap check(config.tile_size_m, config.sh1);  // throws for a bad tile size
}

Publisher::~Publisher() {
  stop();
}

void Publisher::start() {
  if (thread_.joinable()) return;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = false;
  }
  thread_ = std::thread([this] { run(); });
}

void Publisher::stop() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

std::shared_ptr<Topic> Publisher::subscribe(const Target& target) {
  std::lock_guard<std::mutex> lock(mutex_);
  const std::string key = target.key();
  if (auto it = topics_.find(key); it != topics_.end())
    if (auto t = it->second.lock()) return t;
  auto t = std::make_shared<Topic>(target);
  t->feed_ = catalog_.open(target);  // throws UnknownTarget
  t->tiles_ = std::make_unique<TiledMap>(config_.tile_size_m, config_.sh1);
  topics_[key] = t;
  wake_ = true;
  cv_.notify_all();
  return t;
}

void Publisher::run() {
  const auto period = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(config_.publish_period_s));
  std::unique_lock<std::mutex> lock(mutex_);
  while (!stop_) {
    lock.unlock();
    tick(false);
    lock.lock();
    // Wake at the next period, or at once for a new subscription.
    cv_.wait_for(lock,
                 std::min(period, std::chrono::duration_cast<Clock::duration>(
                                      std::chrono::milliseconds(50))),
                 [&] { return stop_ || wake_; });
    wake_ = false;
  }
}

std::size_t Publisher::tick(bool force) {
  std::lock_guard<std::mutex> ticking(tick_mutex_);
  std::vector<std::shared_ptr<Topic>> due;
  const Clock::time_point now = Clock::now();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    for (auto it = topics_.begin(); it != topics_.end();) {
      auto t = it->second.lock();
      if (!t) {  // its last client left
        it = topics_.erase(it);
        continue;
      }
      if (force || now >= t->next_due_) due.push_back(std::move(t));
      ++it;
    }
  }
  const auto period = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(config_.publish_period_s));
  for (const auto& t : due) {
    t->next_due_ = now + period;
    tick_topic(*t, Clock::now());
  }
  if (!due.empty() && on_publish_) on_publish_();
  return due.size();
}

void Publisher::tick_topic(Topic& t, Clock::time_point now) {
  FeedSnapshot snap;
  std::string error;
  try {
    snap = t.feed_->snapshot();
  } catch (const std::exception& e) {
    error = e.what();
    spdlog::warn("viewer: {}: snapshot failed: {}", t.target().key(), error);
    if (t.latest()) return;  // keep what the clients have; try again next tick
    snap.live = t.feed_->live();
  }
  if (snap.gaussians != t.last_gaussians_) {
    try {
      t.tiles_->update(snap.gaussians ? *snap.gaussians : map::Gaussians(0), now);
    } catch (const std::exception& e) {  // an inconsistent snapshot: keep the last tiles
      spdlog::warn("viewer: {}: cannot tile the snapshot: {}", t.target().key(), e.what());
      error = e.what();
    }
    t.last_gaussians_ = snap.gaussians;
  }

  auto state = std::make_shared<PublishedState>();
  state->tick = ++t.ticks_;
  state->tiles = std::make_shared<const TileTable>(t.tiles_->tiles());
  state->live_tiles = t.tiles_->live_tiles();
  state->live = snap.live;
  state->sh1 = t.tiles_->sh1() && snap.gaussians && snap.gaussians->sh_degree >= 1;

  Trajectory traj{std::move(snap.keyframe_poses), snap.current_pose, snap.camera};
  if (traj.current_pose) state->focus = traj.current_pose->translation().cast<float>();
  std::vector<std::uint8_t> traj_bytes = encode_trajectory(traj);
  if (traj_bytes != t.last_trajectory_ || t.trajectory_generation_ == 0) {
    ++t.trajectory_generation_;
    t.last_trajectory_ = traj_bytes;
  }
  state->trajectory = std::make_shared<const std::vector<std::uint8_t>>(std::move(traj_bytes));
  state->trajectory_generation = t.trajectory_generation_;

  nlohmann::json status = snap.status.is_object() ? snap.status : nlohmann::json::object();
  status["live"] = snap.live;
  status["tiles"] = state->live_tiles;
  if (!error.empty()) status["error"] = core::without_paths(error);
  std::string text = status.dump();
  if (text != t.last_status_ || t.status_generation_ == 0) {
    ++t.status_generation_;
    t.last_status_ = std::move(text);
  }
  state->status = std::move(status);
  state->status_generation = t.status_generation_;

  std::lock_guard<std::mutex> lock(t.mutex_);
  t.latest_ = std::move(state);
}

}  // namespace rmgs::viewer
