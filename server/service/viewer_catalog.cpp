#include "service/viewer_catalog.hpp"

#include <algorithm>
#include <chrono>

namespace rmgs::service {
namespace {

using nlohmann::json;

// How long a tick waits for the optimizer's copy: it answers between two iterations.
constexpr std::chrono::milliseconds kSnapshotWait{1000};

// A stored map, loaded once (without images and depth) at the first snapshot.
struct StoredView {
  std::shared_ptr<const map::Gaussians> gaussians;
  std::vector<core::SE3> keyframe_poses;
  std::optional<viewer::CameraModel> camera;
};

StoredView load_stored(storage::MapStore& store, const std::string& map_id) {
  storage::LoadOptions lo;
  lo.images = false;
  lo.depth = false;
  lo.skip_corrupt = true;  // show what is readable; problems are logged by the store's user
  storage::StoredMap m = store.load_map(map_id, lo);
  StoredView v;
  v.gaussians = std::make_shared<const map::Gaussians>(std::move(m.gaussians));
  for (const map::Keyframe& k : m.keyframes)
    if (!k.held_out) v.keyframe_poses.push_back(k.T_world_camera);
  for (const storage::SegmentInfo& s : m.segments)
    if (s.intrinsics && !m.keyframes.empty()) {
      v.camera = viewer::CameraModel{m.keyframes.front().width, m.keyframes.front().height,
                                     s.intrinsics->fx, s.intrinsics->fy};
      break;
    }
  return v;
}

class StoredMapFeed : public viewer::MapFeed {
 public:
  StoredMapFeed(storage::MapStore& store, std::string map_id)
      : store_(store), map_id_(std::move(map_id)) {}
  viewer::FeedSnapshot snapshot() override {
    if (!view_.gaussians) view_ = load_stored(store_, map_id_);
    viewer::FeedSnapshot s;
    s.gaussians = view_.gaussians;
    s.keyframe_poses = view_.keyframe_poses;
    s.camera = view_.camera;
    const storage::MapInfo info = store_.map_info(map_id_);
    s.status = {{"state", "stored"},
                {"keyframes", info.keyframes},
                {"segments", info.segments},
                {"gaussians", info.gaussians}};
    s.live = false;
    return s;
  }
  bool live() const override { return false; }

 private:
  storage::MapStore& store_;
  std::string map_id_;
  StoredView view_;
};

class SessionFeed : public viewer::MapFeed {
 public:
  SessionFeed(std::shared_ptr<Session> s, storage::MapStore& store)
      : session_(std::move(s)), store_(store) {}

  viewer::FeedSnapshot snapshot() override {
    viewer::FeedSnapshot out;
    Pipeline* p = session_->pipeline.get();
    if (session_->finished || !p) {
      // Its optimized map is in the store once `finished` is set.
      if (!stored_.gaussians) stored_ = load_stored(store_, session_->map_id);
      out.gaussians = stored_.gaussians;
      out.keyframe_poses = stored_.keyframe_poses;
      out.camera = stored_.camera;
      out.status = viewer_status_json(session_->final_status);
      out.live = false;
      return out;
    }
    if (std::optional<map::Gaussians> g = p->map_snapshot(kSnapshotWait))
      latest_ = std::make_shared<const map::Gaussians>(std::move(*g));
    out.gaussians = latest_;  // unchanged pointer while no new copy came
    out.keyframe_poses = p->keyframe_camera_poses();
    out.current_pose = p->current_camera_pose();
    if (const auto& c = p->camera())
      out.camera = viewer::CameraModel{c->width, c->height, c->intrinsics.fx, c->intrinsics.fy};
    out.status = viewer_status_json(p->status());
    out.live = live();
    return out;
  }
  bool live() const override { return !session_->finished; }

 private:
  std::shared_ptr<Session> session_;
  storage::MapStore& store_;
  std::shared_ptr<const map::Gaussians> latest_;
  StoredView stored_;
};

PipelineStatus status_of(const Session& s) {
  if (s.finished) return s.final_status;
  return s.pipeline ? s.pipeline->status() : PipelineStatus{};
}

}  // namespace

json viewer_status_json(const PipelineStatus& s) {
  json queues = json::array();
  for (const QueueStatus& q : s.queues)
    queues.push_back({{"name", q.name}, {"depth", q.depth}, {"capacity", q.capacity}});
  return {{"state", to_string(s.state)},
          {"frames", s.frames},
          {"keyframes", s.keyframes},
          {"segments", s.segments},
          {"gaussians", s.gaussians},
          {"loop_closures", s.loop_closures},
          {"real_time_factor", s.real_time_factor},
          {"sensor_time_s", double(s.sensor_time_ns) * 1e-9},
          {"optimizer_iterations", s.optimizer_iterations},
          {"packets_accepted", s.packets_accepted},
          {"packets_rejected", s.packets_rejected},
          {"queues", queues},
          {"tracking",
           {{"frames", s.tracking.frames},
            {"latency_p50_ms", s.tracking.p50_ms},
            {"latency_p99_ms", s.tracking.p99_ms},
            {"latency_max_ms", s.tracking.max_ms},
            {"latency_last_ms", s.tracking.last_ms},
            {"late", s.tracking.late},
            {"dropped", s.tracking.dropped},
            {"resets", s.tracking.resets},
            {"shed_level", s.shedding.level},
            {"optimizer_iterations_shed", s.optimizer_iterations_shed},
            {"keyframes_shed", s.keyframes_shed}}}};
}

json viewer_session_json(const Session& s) {
  const PipelineStatus st = status_of(s);
  return {{"id", s.id},
          {"map_id", s.map_id},
          {"name", s.name},
          {"created_ns", s.created_ns},
          {"live", !s.finished.load()},
          {"state", to_string(st.state)},
          {"frames", st.frames},
          {"keyframes", st.keyframes},
          {"segments", st.segments},
          {"gaussians", st.gaussians},
          {"loop_closures", st.loop_closures},
          {"real_time_factor", st.real_time_factor}};
}

json viewer_map_json(const storage::MapInfo& m) {
  json bounds = nullptr;
  if (m.bounds)
    bounds = {{"min", {m.bounds->min.x(), m.bounds->min.y(), m.bounds->min.z()}},
              {"max", {m.bounds->max.x(), m.bounds->max.y(), m.bounds->max.z()}}};
  return {{"id", m.id},
          {"name", m.name},
          {"created_ns", m.created_ns},
          {"updated_ns", m.updated_ns},
          {"segments", m.segments},
          {"keyframes", m.keyframes},
          {"gaussians", m.gaussians},
          {"bounds", bounds}};
}

std::vector<json> ViewerCatalog::sessions() {
  std::vector<std::shared_ptr<Session>> all = sessions_.all();
  std::stable_sort(all.begin(), all.end(),
                   [](const auto& a, const auto& b) { return a->created_ns > b->created_ns; });
  std::vector<json> out;
  for (const auto& s : all)
    out.push_back(viewer_session_json(*s));
  return out;
}

std::vector<json> ViewerCatalog::maps() {
  std::vector<storage::MapInfo> all = store_.list_maps();  // by creation
  std::vector<json> out;
  for (auto it = all.rbegin(); it != all.rend(); ++it)
    out.push_back(viewer_map_json(*it));
  return out;
}

std::optional<json> ViewerCatalog::session(const std::string& id) {
  const std::shared_ptr<Session> s = sessions_.find(id);
  if (!s) return std::nullopt;
  return viewer_session_json(*s);
}

std::optional<viewer::Target> ViewerCatalog::default_target() {
  std::shared_ptr<Session> newest;
  for (const auto& s : sessions_.all())
    if (!s->finished && s->pipeline && (!newest || s->created_ns > newest->created_ns)) newest = s;
  if (newest) return viewer::Target{viewer::Target::Kind::kSession, newest->id};
  const std::vector<storage::MapInfo> maps = store_.list_maps();
  const storage::MapInfo* latest = nullptr;
  for (const storage::MapInfo& m : maps)
    if (m.gaussians > 0 && (!latest || m.updated_ns >= latest->updated_ns)) latest = &m;
  if (latest) return viewer::Target{viewer::Target::Kind::kMap, latest->id};
  return std::nullopt;
}

std::shared_ptr<viewer::MapFeed> ViewerCatalog::open(const viewer::Target& target) {
  if (target.kind == viewer::Target::Kind::kSession) {
    std::shared_ptr<Session> s = sessions_.find(target.id);
    if (!s) throw viewer::UnknownTarget("unknown session " + target.id);
    return std::make_shared<SessionFeed>(std::move(s), store_);
  }
  try {
    store_.map_info(target.id);
  } catch (const storage::NotFoundError&) {
    throw viewer::UnknownTarget("unknown map " + target.id);
  }
  return std::make_shared<StoredMapFeed>(store_, target.id);
}

}  // namespace rmgs::service
