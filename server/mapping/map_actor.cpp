#include "mapping/map_actor.hpp"

#include "map/rigid_transform.hpp"
#include "mapping/insertion.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <utility>

namespace rmgs::mapping {

namespace {

render::Camera camera_of(const map::Keyframe& k, const CameraIntrinsics& in) {
  render::Camera c;
  c.width = k.width;
  c.height = k.height;
  c.fx = in.fx;
  c.fy = in.fy;
  c.cx = in.cx;
  c.cy = in.cy;
  c.T_camera_world = k.T_world_camera.inverse();
  return c;
}

render::TrainingView training_view(const map::Keyframe& k, const CameraIntrinsics& in) {
  render::TrainingView v;
  v.camera = camera_of(k, in);
  v.rgb.resize(k.rgb.size());
  for (std::size_t i = 0; i < k.rgb.size(); ++i)
    v.rgb[i] = float(k.rgb[i]) / 255.f;
  v.depth = k.depth;  // mask left empty: the backend's support mask applies
  return v;
}

}  // namespace

void MapActorConfig::check() const {
  const auto fail = [](const std::string& what) {
    throw std::invalid_argument("MapActorConfig: " + what);
  };
  if (trainable_segments < 1 || trainable_segments > 1000)
    fail("trainable_segments must be in [1, 1000]");
  if (prune_every < 1 || prune_every > 1000000) fail("prune_every must be in [1, 1e6]");
  if (!(prune_opacity >= 0 && prune_opacity <= 1)) fail("prune_opacity must be in [0, 1]");
  if (!(max_prune_ratio >= 0 && max_prune_ratio <= 1)) fail("max_prune_ratio must be in [0, 1]");
  views.check();
}

MapActorConfig parse_map_actor_config(const core::ConfigNode& s) {
  MapActorConfig c;
  c.trainable_segments = s.get_in_range<int>("trainable_segments", c.trainable_segments, 1, 1000);
  c.prune_every = s.get_in_range<int>("prune_every", c.prune_every, 1, 1000000);
  c.prune_opacity = s.get_in_range<double>("prune_opacity", c.prune_opacity, 0.0, 1.0);
  c.max_prune_ratio = s.get_in_range<double>("max_prune_ratio", c.max_prune_ratio, 0.0, 1.0);
  c.seed = s.get_or<std::uint64_t>("seed", c.seed);
  if (auto v = s.optional_child("views")) c.views = parse_window_sampler_config(*v);
  s.check_no_unknown_keys();
  return c;
}

MapActor::MapActor(std::unique_ptr<render::Backend> backend, const MapActorConfig& config)
    : backend_(std::move(backend)), config_(config), sampler_(config.views, config.seed) {
  config_.check();
  if (!backend_) throw std::invalid_argument("MapActor: null backend");
  stats_.gaussians = backend_->size();
}

MapActor::~MapActor() {
  stop();
}

void MapActor::start(core::ThreadEntry entry) {
  if (thread_.joinable()) return;
  stop_requested_ = false;
  thread_ = std::thread(
      [this, entry = std::move(entry)] { core::enter_thread(entry, [this] { run(); }); });
}

void MapActor::set_idle_slots(int slots) {
  if (slots < 0)
    throw std::invalid_argument("MapActor::set_idle_slots: slots must not be negative, got " +
                                std::to_string(slots));
  idle_slots_ = slots;
}

void MapActor::idle_after(double iteration_s) {
  const int slots = idle_slots_;
  if (slots == 0) return;
  {
    std::lock_guard<std::mutex> lock(stats_mutex_);
    stats_.iterations_shed += std::uint64_t(slots);
  }
  const auto until = std::chrono::steady_clock::now() +
                     std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                         std::chrono::duration<double>(iteration_s * slots));
  // A command cuts the idle short: it is applied (a snapshot must not wait out the idle)
  // and the rest of the idle is kept.
  for (;;) {
    {
      std::unique_lock<std::mutex> lock(queue_mutex_);
      if (!queue_cv_.wait_until(lock, until, [&] { return stop_requested_ || !queue_.empty(); }))
        return;  // timed out: the idle is over
      if (stop_requested_) return;
    }
    apply_pending();
  }
}

void MapActor::stop() {
  if (!thread_.joinable()) return;
  {
    std::lock_guard<std::mutex> lock(queue_mutex_);
    stop_requested_ = true;
  }
  queue_cv_.notify_all();
  thread_.join();
}

void MapActor::enqueue(Command c) {
  {
    std::lock_guard<std::mutex> lock(queue_mutex_);
    queue_.push_back(std::move(c));
  }
  queue_cv_.notify_all();
}

void MapActor::insert_segment(map::Gaussians gaussians, std::uint32_t segment_id,
                              std::vector<map::Keyframe> keyframes,
                              const CameraIntrinsics& intrinsics) {
  gaussians.check_consistent();
  if (!(intrinsics.fx > 0 && intrinsics.fy > 0))
    throw std::invalid_argument("MapActor::insert_segment: focal lengths must be positive");
  for (map::Keyframe& k : keyframes) {
    k.check_consistent();
    k.segment_id = segment_id;
  }
  {
    std::lock_guard<std::mutex> lock(queue_mutex_);
    if (!accepted_segments_.insert(segment_id).second)
      throw std::invalid_argument("MapActor::insert_segment: segment " +
                                  std::to_string(segment_id) + " was already inserted");
    queue_.push_back(Insert{std::move(gaussians), segment_id, std::move(keyframes), intrinsics});
  }
  queue_cv_.notify_all();
}

void MapActor::apply_correction(std::uint32_t segment_id, const core::SE3& T) {
  enqueue(Correction{segment_id, T});
}

std::future<map::Gaussians> MapActor::request_snapshot() {
  Snapshot s;
  std::future<map::Gaussians> f = s.promise.get_future();
  {
    std::lock_guard<std::mutex> lock(queue_mutex_);
    if (failed_)
      s.promise.set_exception(failed_);
    else
      queue_.push_back(std::move(s));
  }
  queue_cv_.notify_all();
  return f;
}

std::future<MapActor::SegmentedSnapshot> MapActor::request_segmented_snapshot() {
  Snapshot s;
  s.segmented = std::make_shared<std::promise<SegmentedSnapshot>>();
  std::future<SegmentedSnapshot> f = s.segmented->get_future();
  {
    std::lock_guard<std::mutex> lock(queue_mutex_);
    if (failed_)
      s.segmented->set_exception(failed_);
    else
      queue_.push_back(std::move(s));
  }
  queue_cv_.notify_all();
  return f;
}

MapActorStats MapActor::stats() const {
  std::lock_guard<std::mutex> lock(stats_mutex_);
  return stats_;
}

std::map<std::uint64_t, std::uint64_t> MapActor::trained_view_counts() const {
  std::lock_guard<std::mutex> lock(stats_mutex_);
  return view_counts_;
}

std::optional<core::SE3> MapActor::keyframe_pose(std::uint64_t keyframe_id) const {
  std::lock_guard<std::mutex> lock(stats_mutex_);
  const auto it = poses_.find(keyframe_id);
  if (it == poses_.end()) return std::nullopt;
  return it->second;
}

std::map<std::uint64_t, core::SE3> MapActor::keyframe_poses() const {
  std::lock_guard<std::mutex> lock(stats_mutex_);
  return poses_;
}

void MapActor::run() {
  try {
    while (!stop_requested_) {
      apply_pending();
      double loss = 0;
      const auto t0 = std::chrono::steady_clock::now();
      if (iterate(&loss)) {
        {
          std::lock_guard<std::mutex> lock(stats_mutex_);
          if (stats_.iterations == 0) stats_.first_loss = loss;
          ++stats_.iterations;
          stats_.last_loss = loss;
        }
        idle_after(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
        continue;
      }
      // Nothing to train: sleep until a command or stop() arrives.
      std::unique_lock<std::mutex> lock(queue_mutex_);
      queue_cv_.wait(lock, [&] { return stop_requested_ || !queue_.empty(); });
    }
  } catch (const std::exception& e) {
    {
      std::lock_guard<std::mutex> lock(stats_mutex_);
      stats_.error = e.what();
    }
    // Nobody will apply what is queued: waiting readers get the error instead of blocking.
    std::lock_guard<std::mutex> lock(queue_mutex_);
    failed_ = std::make_exception_ptr(std::runtime_error(std::string("MapActor: ") + e.what()));
    for (Command& c : queue_)
      if (auto* snap = std::get_if<Snapshot>(&c)) {
        if (snap->segmented)
          snap->segmented->set_exception(failed_);
        else
          snap->promise.set_exception(failed_);
      }
    queue_.clear();
  }
}

void MapActor::apply_pending() {
  std::vector<Command> batch;
  {
    std::lock_guard<std::mutex> lock(queue_mutex_);
    batch.swap(queue_);
  }
  for (Command& c : batch)
    std::visit([this](auto& cmd) { apply(cmd); }, c);
}

void MapActor::apply(Insert& c) {
  backend_->add(c.gaussians, c.segment);
  segments_.insert(c.segment);
  for (map::Keyframe& k : c.keyframes) {
    {
      std::lock_guard<std::mutex> lock(stats_mutex_);
      poses_[k.id] = k.T_world_camera;
    }
    View v{std::move(k), {}};
    v.view = training_view(v.keyframe, c.intrinsics);
    (v.keyframe.held_out ? held_out_ : views_).push_back(std::move(v));
  }
  update_frozen();
  std::lock_guard<std::mutex> lock(stats_mutex_);
  publish_map_stats();
}

void MapActor::apply(Correction& c) {
  if (!segments_.count(c.segment)) return;
  backend_->transform_segment(c.segment, c.T);
  for (std::vector<View>* list : {&views_, &held_out_})
    for (View& v : *list) {
      if (v.keyframe.segment_id != c.segment) continue;
      map::rigid_transform(v.keyframe, c.T);
      v.view.camera.T_camera_world = v.keyframe.T_world_camera.inverse();
      std::lock_guard<std::mutex> lock(stats_mutex_);
      poses_[v.keyframe.id] = v.keyframe.T_world_camera;
    }
}

void MapActor::deduplicate_segment(std::uint32_t segment_id, double radius_m) {
  if (!(radius_m > 0)) throw std::invalid_argument("MapActor::deduplicate_segment: radius <= 0");
  enqueue(Deduplicate{segment_id, radius_m});
}

void MapActor::apply(Deduplicate& c) {
  if (!segments_.count(c.segment)) return;
  const map::Gaussians g = backend_->snapshot();
  const std::vector<std::uint32_t> seg = backend_->segment_ids();
  ProximityIndex others(c.radius_m);
  for (std::size_t i = 0; i < g.size(); ++i)
    if (seg[i] != c.segment) others.insert(g.means[i]);
  std::vector<std::uint8_t> mask(g.size(), 0);
  std::size_t n = 0;
  for (std::size_t i = 0; i < g.size(); ++i)
    if (seg[i] == c.segment && others.has_neighbor(g.means[i])) {
      mask[i] = 1;
      ++n;
    }
  if (n == 0) return;
  backend_->remove(mask);
  std::lock_guard<std::mutex> lock(stats_mutex_);
  stats_.pruned += n;
  publish_map_stats();
}

void MapActor::apply(Snapshot& c) {
  if (c.segmented)
    c.segmented->set_value({backend_->snapshot(), backend_->segment_ids()});
  else
    c.promise.set_value(backend_->snapshot());
}

void MapActor::update_frozen() {
  // The K highest segment ids are trainable; changes only are sent to the backend.
  std::size_t rank = 0;
  for (auto it = segments_.rbegin(); it != segments_.rend(); ++it, ++rank) {
    const bool freeze = !all_trainable_ && rank >= std::size_t(config_.trainable_segments);
    if (freeze == bool(frozen_.count(*it))) continue;
    backend_->set_segment_frozen(*it, freeze);
    if (freeze)
      frozen_.insert(*it);
    else
      frozen_.erase(*it);
  }
}

bool MapActor::iterate(double* loss, bool uniform) {
  std::vector<ViewCandidate> candidates;
  candidates.reserve(views_.size());
  for (const View& v : views_)
    candidates.push_back({v.keyframe.id, v.keyframe.segment_id, false});
  const std::vector<std::uint64_t> ids =
      uniform ? sampler_.sample_uniform(candidates,
                                        config_.views.recent_views + config_.views.history_views)
              : sampler_.sample(candidates);
  if (ids.empty()) return false;

  std::vector<const render::TrainingView*> batch;
  for (const std::uint64_t id : ids)
    for (const View& v : views_)
      if (v.keyframe.id == id) batch.push_back(&v.view);
  *loss = backend_->train_step(batch).loss;
  {
    std::lock_guard<std::mutex> lock(stats_mutex_);
    for (const std::uint64_t id : ids)
      ++view_counts_[id];
  }
  if (++total_iterations_ % std::uint64_t(config_.prune_every) == 0) prune();
  return true;
}

void MapActor::prune() {
  const map::Gaussians g = backend_->snapshot();
  const auto sigmoid = [](float x) { return 1.0 / (1.0 + std::exp(-double(x))); };
  std::vector<std::size_t> low;
  for (std::size_t i = 0; i < g.size(); ++i)
    if (sigmoid(g.opacity_logits[i]) < config_.prune_opacity) low.push_back(i);
  const auto cap = std::size_t(std::floor(config_.max_prune_ratio * double(g.size())));
  if (low.size() > cap) {
    // Over the bound: the most transparent go first.
    std::nth_element(
        low.begin(), low.begin() + std::ptrdiff_t(cap), low.end(),
        [&](std::size_t a, std::size_t b) { return g.opacity_logits[a] < g.opacity_logits[b]; });
    low.resize(cap);
  }
  if (low.empty()) return;
  std::vector<std::uint8_t> mask(g.size(), 0);
  for (const std::size_t i : low)
    mask[i] = 1;
  backend_->remove(mask);
  std::lock_guard<std::mutex> lock(stats_mutex_);
  stats_.pruned += low.size();
  publish_map_stats();
}

void MapActor::publish_map_stats() {
  stats_.gaussians = backend_->size();
  stats_.segments = segments_.size();
  stats_.keyframes = views_.size();
  stats_.held_out = held_out_.size();
}

map::Gaussians MapActor::snapshot_now() {
  if (thread_.joinable())
    throw std::logic_error("MapActor::snapshot_now: the actor thread is running");
  apply_pending();
  return backend_->snapshot();
}

std::vector<std::uint32_t> MapActor::segment_ids_now() {
  if (thread_.joinable())
    throw std::logic_error("MapActor::segment_ids_now: the actor thread is running");
  apply_pending();
  return backend_->segment_ids();
}

std::vector<MapActor::HeldOutRender> MapActor::render_held_out() {
  if (thread_.joinable())
    throw std::logic_error("MapActor::render_held_out: the actor thread is running");
  apply_pending();
  std::vector<HeldOutRender> out;
  out.reserve(held_out_.size());
  for (const View& v : held_out_)
    out.push_back({v.keyframe, backend_->render(v.view.camera)});
  return out;
}

RefineReport MapActor::refine(const RefineBudget& budget) {
  if (thread_.joinable()) throw std::logic_error("MapActor::refine: the actor thread is running");
  if (budget.iterations == 0 && !(budget.seconds > 0))
    throw std::invalid_argument("MapActor::refine: the budget sets no limit");
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  const auto elapsed = [&] { return std::chrono::duration<double>(Clock::now() - t0).count(); };
  apply_pending();
  if (budget.all_trainable && !all_trainable_) {
    all_trainable_ = true;
    update_frozen();
  }
  RefineReport r;
  while ((budget.iterations == 0 || r.iterations < budget.iterations) &&
         (!(budget.seconds > 0) || elapsed() < budget.seconds)) {
    double loss = 0;
    if (!iterate(&loss, budget.uniform_views)) break;
    if (r.iterations == 0) r.first_loss = loss;
    ++r.iterations;
    r.last_loss = loss;
    std::lock_guard<std::mutex> lock(stats_mutex_);
    ++stats_.refine_iterations;
    stats_.refine_last_loss = loss;
  }
  r.seconds = elapsed();
  return r;
}

}  // namespace rmgs::mapping
