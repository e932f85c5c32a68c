#include "service/slam_service.hpp"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "core/error.hpp"
#include "core/log.hpp"
#include "core/process_memory.hpp"
#include "core/remote_text.hpp"
#include "core/secret.hpp"
#include "sensors/proto_conversion.hpp"
#include "sensors/sensor_config.hpp"
#include "service/map_seed.hpp"
#include "service/mapping_report.hpp"
#include "service/sensor_ingest.hpp"
#include "service/session_checkpoints.hpp"
#include "service/session_mode.hpp"
#include "service/session_status_proto.hpp"

namespace rmgs::service {

namespace fs = std::filesystem;

namespace {

std::int64_t steady_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

constexpr std::size_t kMaxExportChunk = 4u << 20;
constexpr std::size_t kMaxNameBytes = 256;  // a session or map name: shown, stored, logged

grpc::Status not_found(const std::string& what) {
  return grpc::Status(grpc::StatusCode::NOT_FOUND, what);
}

}  // namespace

SlamService::SlamService(ServerConfig config, std::string token)
    : config_(std::move(config)), token_(std::move(token)), sessions_(config_.max_sessions) {
  std::error_code ec;
  fs::create_directories(fs::path(config_.data_dir) / "sessions", ec);
  if (ec) throw core::InputError("data dir " + config_.data_dir + ": " + ec.message());
  store_ = storage::MapStore::open_dir(config_.data_dir);
  if (config_.idle_finish_s > 0) idle_finisher_ = std::thread([this] { finish_idle_loop(); });
}

SlamService::~SlamService() {
  {
    std::lock_guard<std::mutex> lock(idle_mutex_);
    stopping_ = true;
  }
  idle_cv_.notify_all();
  if (idle_finisher_.joinable()) idle_finisher_.join();
}

int SlamService::finish_idle_sessions() {
  int n = 0;
  const std::int64_t limit_ns = std::int64_t(config_.idle_finish_s * 1e9);
  for (const auto& s : sessions_.all()) {
    if (s->finished || !s->pipeline || s->open_streams > 0) continue;
    if (steady_ns() - s->last_activity_ns < limit_ns) continue;
    spdlog::info("session {}: no client has streamed for {:.0f} s: finishing it", s->id,
                 config_.idle_finish_s);
    mapping::RefineBudget refine;
    refine.seconds = config_.finish_refine_s;
    if (config_.finish_refine_s <= 0) refine = {};
    if (finish(*s, refine, "idle").ok()) ++n;
  }
  return n;
}

void SlamService::finish_idle_loop() {
  // Checked every second, or a tenth of the timeout when that is shorter (tests).
  const auto period = std::chrono::duration<double>(std::min(1.0, config_.idle_finish_s / 10));
  std::unique_lock<std::mutex> lock(idle_mutex_);
  while (!idle_cv_.wait_for(lock, period, [this] { return stopping_; })) {
    if (shutting_down_) continue;
    lock.unlock();
    finish_idle_sessions();
    lock.lock();
  }
}

std::string SlamService::session_dir(const std::string& session_id) const {
  return (fs::path(config_.data_dir) / "sessions" / session_id).string();
}

grpc::Status SlamService::admit(const grpc::ServerContext* ctx) const {
  if (shutting_down_)
    return grpc::Status(grpc::StatusCode::UNAVAILABLE, "the server is shutting down");
  if (token_.empty()) return grpc::Status::OK;
  const auto& md = ctx->client_metadata();
  const auto it = md.find("authorization");
  if (it == md.end())
    return grpc::Status(grpc::StatusCode::UNAUTHENTICATED,
                        "missing `authorization: Bearer <token>` metadata");
  const std::string_view presented(it->second.data(), it->second.size());
  const std::string_view bearer = "Bearer ";
  if (presented.substr(0, bearer.size()) != bearer ||
      !core::equal_secret(presented.substr(bearer.size()), token_))
    return grpc::Status(grpc::StatusCode::UNAUTHENTICATED, "wrong bearer token");
  return grpc::Status::OK;
}

grpc::Status SlamService::CreateSession(grpc::ServerContext* ctx,
                                        const v1::CreateSessionRequest* req,
                                        v1::CreateSessionResponse* resp) {
  if (!req->has_sensors())
    return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, "sensors: required");
  if (req->name().size() > kMaxNameBytes)
    return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT,
                        "name: at most " + std::to_string(kMaxNameBytes) + " bytes");
  if (std::any_of(req->name().begin(), req->name().end(),
                  [](char c) { return static_cast<unsigned char>(c) < 0x20 || c == 0x7f; }))
    return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT,
                        "name: control characters (a new line, a tab, ...) are not allowed");
  sensors::SensorConfig rig;
  try {
    rig = sensors::from_proto(req->sensors());
  } catch (const std::exception& e) {
    return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, std::string("sensors: ") + e.what());
  }
  PipelineConfig pc = config_.pipeline;
  try {
    pc.frontend.mode = session_mode(req->mode(), pc.frontend.mode, rig.has_camera);
  } catch (const core::InputError& e) {
    return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, e.what());
  }
  const auto exhausted = [&] {
    return grpc::Status(
        grpc::StatusCode::RESOURCE_EXHAUSTED,
        "the server runs its maximum of " + std::to_string(sessions_.max_active()) + " sessions");
  };
  if (sessions_.active() >= sessions_.max_active()) return exhausted();

  // A stored map to extend: claimed (one running session per map), loaded with its images,
  // and handed to the pipeline as its seed.
  const bool extending = !req->extend_map_id().empty();
  if (!extending && req->has_initial_pose())
    return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT,
                        "initial_pose: only meaningful with extend_map_id");
  std::string map_id = req->extend_map_id();
  struct Claim {
    SessionRegistry* registry = nullptr;
    std::string map_id;
    ~Claim() {
      if (registry) registry->release_map(map_id);
    }
  } claim;
  MapSeed seed;
  std::vector<storage::SegmentInfo> stored_segments;
  if (extending) {
    storage::MapInfo info;
    try {
      info = store_->map_info(map_id);
    } catch (const storage::NotFoundError&) {
      return not_found("map '" + map_id + "'");
    } catch (const std::exception& e) {
      return grpc::Status(grpc::StatusCode::INTERNAL, std::string("map store: ") + e.what());
    }
    if (!sessions_.claim_map(map_id))
      return grpc::Status(grpc::StatusCode::FAILED_PRECONDITION,
                          "map " + map_id + " is in use by another running session");
    claim.registry = &sessions_;
    claim.map_id = map_id;
    if (pc.frontend.mode == frontend::FrontendMode::kLio)
      return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT,
                          "extend_map_id: extending a map needs a mapping session (a camera "
                          "and the livo mode)");
    const int degree = pc.mapper.init.sh_degree;
    if (info.sh_degree >= 0 && info.sh_degree != degree)
      return grpc::Status(grpc::StatusCode::FAILED_PRECONDITION,
                          "map " + map_id + " has SH degree " + std::to_string(info.sh_degree) +
                              ", this server maps with degree " + std::to_string(degree));
    std::optional<core::SE3> T_map_first_imu;
    try {
      if (req->has_initial_pose())
        T_map_first_imu = sensors::from_proto(req->initial_pose(), "initial_pose");
    } catch (const std::exception& e) {
      return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, e.what());
    }
    try {
      const auto t0 = std::chrono::steady_clock::now();
      storage::LoadOptions lo;
      lo.skip_corrupt = true;  // a damaged segment is left out, not the whole map
      storage::StoredMap stored = store_->load_map(map_id, lo);
      for (const std::string& p : stored.problems)
        spdlog::warn("map {}: left out of the extension: {}", map_id, p);
      stored_segments = stored.segments;
      seed = map_seed_from_store(std::move(stored));
      seed.T_map_first_imu = T_map_first_imu;
      spdlog::info("map {} loaded to extend: {} segments, {} Gaussians, {} keyframes ({:.1f} s)",
                   map_id, seed.segments.size(), seed.gaussians(), seed.keyframes(),
                   std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    } catch (const core::InputError& e) {
      return grpc::Status(grpc::StatusCode::FAILED_PRECONDITION,
                          "map " + map_id + " cannot be extended: " + e.what());
    } catch (const std::exception& e) {
      return grpc::Status(grpc::StatusCode::INTERNAL, std::string("map store: ") + e.what());
    }
  }

  // The store gives the ids; the session is registered (counting against the cap) before
  // its pipeline exists, since the pipeline's checkpoint observer refers to it.
  std::string session_id;
  try {
    if (!extending) {
      map_id = store_->create_map(req->name().empty() ? "session map" : req->name());
      sessions_.claim_map(map_id);  // a new id: nobody else holds it
      claim.registry = &sessions_;
      claim.map_id = map_id;
    }
    session_id = store_->create_session(map_id, sensors::sensor_config_to_yaml(rig));
  } catch (const std::exception& e) {
    return grpc::Status(grpc::StatusCode::INTERNAL, std::string("map store: ") + e.what());
  }
  // A stored session that never runs is closed at once, with why, so no open one dangles.
  const auto abandon = [&](const std::string& why) {
    try {
      store_->finish_session(session_id, nlohmann::json{{"error", why}}.dump());
    } catch (const std::exception& e) {
      spdlog::warn("session {}: closing it in the store failed: {}", session_id, e.what());
    }
  };
  const auto s = sessions_.create(req->name(), session_id, map_id);
  if (!s) {
    abandon("not started: the server was at its session cap");
    return exhausted();
  }
  claim.registry = nullptr;  // the session holds the map now; finishing it releases it
  s->last_activity_ns = steady_ns();
  s->checkpoints = std::make_unique<storage::CheckpointBuffer>(
      *store_, session_id, std::size_t(config_.checkpoint_every_segments));
  if (extending) remember_stored_segments(*s, stored_segments);
  try {
    s->pipeline = std::make_unique<Pipeline>(pc, rig, std::vector<frontend::PoseSample>{},
                                             checkpoint_observer(*s), std::move(seed));
  } catch (const std::exception& e) {
    sessions_.remove(s->id);
    abandon(std::string("not started: ") + e.what());
    const bool input = dynamic_cast<const core::InputError*>(&e) != nullptr;
    return grpc::Status(input ? grpc::StatusCode::INVALID_ARGUMENT : grpc::StatusCode::INTERNAL,
                        e.what());
  }
  spdlog::info("session {} (map {}{}) created: {}", s->id, s->map_id,
               extending ? ", extending it" : "", req->name());
  resp->set_session_id(s->id);
  resp->set_map_id(s->map_id);
  return grpc::Status::OK;
}

grpc::Status SlamService::StreamSensors(grpc::ServerContext* ctx, SensorRequestStream& stream,
                                        v1::StreamSensorsResponse* resp) {
  v1::StreamSensorsRequest first;
  if (auto st = read_first_message(stream, &first); !st.ok()) return st;
  const auto s = sessions_.find(first.session_id());
  if (!s) return not_found("session '" + first.session_id() + "' (the first message names it)");
  if (s->finished)
    return grpc::Status(grpc::StatusCode::FAILED_PRECONDITION, "session " + s->id + " is finished");
  // Open while reading: an idle session is one no client streams to (see idle_finish_s).
  struct Streaming {
    Session& s;
    explicit Streaming(Session& x) : s(x) { ++s.open_streams; }
    ~Streaming() {
      s.last_activity_ns = steady_ns();
      --s.open_streams;
    }
  } streaming(*s);
  // Reading on while the ingest queue is full is what pushes back: push() waits, the ingest
  // stops reading, and HTTP/2 flow control reaches the client.
  SensorIngest ingest({[&](sensors::SensorPacket p, std::string* why) {
                         return s->pipeline->push(std::move(p), why);
                       },
                       [&](const std::string& why) { s->pipeline->count_rejection(why); }});
  return ingest.run(
      first, stream, [ctx] { return ctx->IsCancelled(); }, resp);
}

grpc::Status SlamService::WatchSession(grpc::ServerContext* ctx, const v1::WatchSessionRequest* req,
                                       grpc::ServerWriter<v1::SessionUpdate>* writer) {
  const auto s = sessions_.find(req->session_id());
  if (!s) return not_found("session '" + req->session_id() + "'");
  // Chosen: 2 updates per second by default, at most 50.
  const double hz = req->max_rate_hz() > 0 ? std::min(50.0, req->max_rate_hz()) : 2.0;
  const auto period = std::chrono::duration<double>(1.0 / hz);
  for (;;) {
    v1::SessionUpdate u;
    const bool done = s->finished.load();
    *u.mutable_status() = done ? session_status_to_proto(*s, s->final_status)
                               : session_status_to_proto(*s, s->pipeline->status());
    if (!writer->Write(u)) break;  // the client left
    if (done || ctx->IsCancelled() || shutting_down_) break;
    std::this_thread::sleep_for(period);
  }
  return grpc::Status::OK;
}

grpc::Status SlamService::GetSession(grpc::ServerContext* ctx, const v1::GetSessionRequest* req,
                                     v1::SessionStatus* resp) {
  const auto s = sessions_.find(req->session_id());
  if (!s) return not_found("session '" + req->session_id() + "'");
  *resp = s->finished ? session_status_to_proto(*s, s->final_status)
                      : session_status_to_proto(*s, s->pipeline->status());
  return grpc::Status::OK;
}

grpc::Status SlamService::finish(Session& s, const mapping::RefineBudget& refine, const char* by) {
  std::lock_guard<std::mutex> lock(s.finish_mutex);
  if (s.finished) return grpc::Status::OK;
  s.finished_by = by;
  const auto t0 = std::chrono::steady_clock::now();
  OfflineMappingResult r;
  try {
    static_cast<PipelineResult&>(r) = s.pipeline->finish(refine);
  } catch (const std::exception& e) {
    s.final_status = s.pipeline->status();
    sessions_.mark_finished(s);
    return grpc::Status(grpc::StatusCode::FAILED_PRECONDITION,
                        "session " + s.id + " failed: " + e.what());
  }
  r.total_wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() + r.live_wall_s;
  r.peak_rss_mib = core::peak_resident_mib();
  std::optional<eval::HeldoutReport> heldout;
  if (!r.held_out.empty()) heldout = score_held_out(r, {});
  RunDescription d;
  d.bag = "grpc session " + s.id;
  d.init_variant = mapping::to_string(config_.pipeline.mapper.variant);
  d.train_scale = config_.pipeline.mapper.train_scale;
  d.refine_s = refine.seconds;
  d.refine_iterations = refine.iterations;
  const nlohmann::json session = {
      {"session",
       {{"id", s.id}, {"map_id", s.map_id}, {"name", s.name}, {"finished_by", s.finished_by}}}};
  nlohmann::json report = session;
  s.final_status = s.pipeline->status();
  try {
    // The data dir is the server's own: a link planted in it must not redirect the writes.
    if (fs::is_symlink(session_dir(s.id)))
      throw core::InputError("sessions/" + s.id + " is a symbolic link; not following it");
    report =
        write_mapping_outputs(session_dir(s.id), d, r, heldout ? &*heldout : nullptr, 4, session);
    // The optimized Gaussians replace the checkpointed initial ones, segment by segment.
    std::lock_guard<std::mutex> lock(s.checkpoint_mutex);
    std::map<std::uint32_t, storage::SegmentRecord> records;
    const map::Gaussians& g = r.gaussians;
    const std::size_t coeffs = std::size_t(g.sh_coeffs()) * 3;
    for (std::size_t i = 0; i < r.gaussian_segments.size(); ++i) {
      const std::uint32_t id = r.gaussian_segments[i];
      auto [it, fresh] = records.try_emplace(id, s.segment_meta[id]);  // loopframes, intrinsics
      if (fresh) {
        it->second.id = id;
        it->second.gaussians = map::Gaussians(g.sh_degree);
      }
      it->second.gaussians.push_back(g.means[i], g.log_scales[i], g.rotations[i],
                                     g.opacity_logits[i],
                                     std::vector<float>(g.sh_of(i), g.sh_of(i) + coeffs));
    }
    for (auto& [id, rec] : records)
      s.checkpoints->add_segment(std::move(rec));
    s.checkpoints->set_report(report.dump());
    s.checkpoints->flush();
    store_->finish_session(s.id, report.dump());
  } catch (const std::exception& e) {
    s.final_status.errors.push_back(std::string("storing the map: ") + e.what());
    if (!report.contains("timing")) {  // the outputs were not written: the report still is
      report = mapping_report_json(d, r, heldout ? &*heldout : nullptr);
      report.update(session);
    }
  }
  s.report_json = report.dump();
  s.final_psnr_db = heldout ? heldout->psnr_mean : 0.0;
  s.duration_s = r.stream_s;
  s.processing_s = r.total_wall_s;
  sessions_.mark_finished(s);
  spdlog::info("session {} finished: {} frames, {} Gaussians, map {} stored, outputs in {}", s.id,
               s.final_status.frames, r.gaussians.size(), s.map_id, session_dir(s.id));
  return grpc::Status::OK;
}

grpc::Status SlamService::FinishSession(grpc::ServerContext* ctx,
                                        const v1::FinishSessionRequest* req,
                                        v1::FinishSessionResponse* resp) {
  const auto s = sessions_.find(req->session_id());
  if (!s) return not_found("session '" + req->session_id() + "'");
  mapping::RefineBudget refine;
  if (req->refinement_iterations() > 0) {
    refine.iterations = req->refinement_iterations();
    refine.seconds = config_.max_refine_s;  // whichever ends first
  } else
    refine.seconds = config_.finish_refine_s;
  if (auto st = finish(*s, refine, "client"); !st.ok()) return st;
  v1::SessionReport* rep = resp->mutable_report();
  *rep->mutable_status() = session_status_to_proto(*s, s->final_status);
  rep->set_duration_s(s->duration_s);
  rep->set_processing_s(s->processing_s);
  rep->set_final_psnr_db(s->final_psnr_db);
  rep->set_report_json(core::without_paths(s->report_json));  // it quotes internal errors
  return grpc::Status::OK;
}

int SlamService::checkpoint_running_sessions() {
  int stored = 0;
  for (const auto& s : sessions_.all()) {
    if (s->finished) continue;
    mapping::RefineBudget none;  // a shutdown has no time for refinement
    if (finish(*s, none, "shutdown").ok()) ++stored;
  }
  return stored;
}

grpc::Status SlamService::ListMaps(grpc::ServerContext* ctx, const v1::ListMapsRequest*,
                                   v1::ListMapsResponse* resp) {
  try {
    for (const storage::MapInfo& i : store_->list_maps()) {
      v1::MapInfo* m = resp->add_maps();
      m->set_map_id(i.id);
      m->set_name(i.name);
      m->set_created_ns(i.created_ns);
      m->set_updated_ns(i.updated_ns);
      m->set_session_count(std::uint32_t(i.sessions));
      m->set_gaussian_count(i.gaussians);
      m->set_keyframe_count(std::uint32_t(i.keyframes));
      m->set_segment_count(std::uint32_t(i.segments));
      if (i.bounds) {
        const auto set = [](v1::Vec3* v, const core::Vec3& p) {
          v->set_x(p.x());
          v->set_y(p.y());
          v->set_z(p.z());
        };
        set(m->mutable_bounds_min(), i.bounds->min);
        set(m->mutable_bounds_max(), i.bounds->max);
      }
    }
  } catch (const std::exception& e) {
    return grpc::Status(grpc::StatusCode::INTERNAL, std::string("map store: ") + e.what());
  }
  return grpc::Status::OK;
}

grpc::Status SlamService::ExportMap(grpc::ServerContext* ctx, const v1::ExportMapRequest* req,
                                    grpc::ServerWriter<v1::ExportChunk>* writer) {
  if (req->format() != v1::EXPORT_FORMAT_PLY && req->format() != v1::EXPORT_FORMAT_TUM)
    return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, "format: PLY or TUM");
  // Written by the store to a private temporary file, then streamed and removed.
  const fs::path file = fs::path(config_.data_dir) / "sessions" /
                        (".export-" + std::to_string(now_ns()) + "-" +
                         std::to_string(std::hash<std::string>{}(req->map_id())));
  try {
    if (req->format() == v1::EXPORT_FORMAT_PLY)
      store_->export_ply(req->map_id(), file.string());
    else
      store_->export_tum(req->map_id(), file.string());
  } catch (const storage::NotFoundError&) {
    return not_found("map '" + req->map_id() + "'");
  } catch (const std::exception& e) {
    return grpc::Status(grpc::StatusCode::INTERNAL, std::string("export: ") + e.what());
  }
  struct Remove {
    fs::path p;
    ~Remove() {
      std::error_code ec;
      fs::remove(p, ec);
    }
  } remove_after{file};
  std::ifstream f(file, std::ios::binary);
  if (!f) return grpc::Status(grpc::StatusCode::INTERNAL, "cannot read " + file.string());
  const std::uint64_t total = fs::file_size(file);
  // Bounded: the client's number sizes a server allocation.
  const std::size_t chunk = req->chunk_bytes() > 0
                                ? std::min<std::size_t>(req->chunk_bytes(), kMaxExportChunk)
                                : (1u << 20);
  std::string buf(chunk, '\0');
  std::uint64_t offset = 0;
  do {
    f.read(buf.data(), std::streamsize(chunk));
    const std::size_t n = std::size_t(f.gcount());
    v1::ExportChunk c;
    c.set_data(buf.data(), n);
    c.set_offset(offset);
    c.set_total_bytes(total);
    offset += n;
    c.set_last(offset >= total);
    if (!writer->Write(c)) break;
    if (ctx->IsCancelled()) break;
  } while (offset < total);
  return grpc::Status::OK;
}

}  // namespace rmgs::service
