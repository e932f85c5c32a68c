#include "lib/slam_client.hpp"

#include <grpcpp/client_context.h>
#include <grpcpp/create_channel.h>
#include <grpcpp/security/credentials.h>
#include <grpcpp/support/channel_arguments.h>

#include <cstdio>
#include <fstream>

#include "core/error.hpp"
#include "lib/rpc_error.hpp"
#include "sensors/proto_conversion.hpp"

namespace rmgs::client {
namespace {

std::string trim(const std::string& s) {
  const char* ws = " \t\r\n\f\v";
  const auto b = s.find_first_not_of(ws);
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(ws);
  return s.substr(b, e - b + 1);
}

v1::TrackingMode mode_to_proto(TrackingMode m) {
  switch (m) {
    case TrackingMode::kLio:
      return v1::TRACKING_MODE_LIO;
    case TrackingMode::kLivo:
      return v1::TRACKING_MODE_LIVO;
    case TrackingMode::kAuto:
      break;
  }
  return v1::TRACKING_MODE_UNSPECIFIED;
}

}  // namespace

std::string read_token_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw core::InputError("token file " + path + ": cannot be read");
  std::string line;
  std::getline(in, line);
  if (in.bad()) throw core::InputError("token file " + path + ": cannot be read");
  const std::string token = trim(line);
  if (token.empty()) throw core::InputError("token file " + path + ": the first line is empty");
  return token;
}

TrackingMode parse_tracking_mode(const std::string& text) {
  if (text == "auto") return TrackingMode::kAuto;
  if (text == "lio") return TrackingMode::kLio;
  if (text == "livo") return TrackingMode::kLivo;
  throw core::InputError("tracking mode '" + text + "': expected auto, lio or livo");
}

v1::ExportFormat parse_export_format(const std::string& text) {
  if (text == "ply") return v1::EXPORT_FORMAT_PLY;
  if (text == "tum") return v1::EXPORT_FORMAT_TUM;
  throw core::InputError("export format '" + text + "': expected ply or tum");
}

namespace {

std::shared_ptr<grpc::Channel> make_channel(const std::string& target) {
  grpc::ChannelArguments args;
  // ExportMap chunks may be asked for up to 64 MiB; gRPC's default receive limit is 4 MiB.
  args.SetMaxReceiveMessageSize(kMaxReceiveMessageBytes);
  return grpc::CreateCustomChannel(target, grpc::InsecureChannelCredentials(), args);
}

}  // namespace

SlamClient::SlamClient(ClientOptions options) : SlamClient(make_channel(options.target), options) {}

SlamClient::SlamClient(std::shared_ptr<grpc::ChannelInterface> channel, ClientOptions options)
    : options_(std::move(options)),
      channel_(std::move(channel)),
      stub_(v1::Slam::NewStub(channel_)) {}

SlamClient::~SlamClient() = default;

void SlamClient::prepare(grpc::ClientContext& context, std::chrono::milliseconds timeout) const {
  if (!options_.token.empty()) context.AddMetadata("authorization", "Bearer " + options_.token);
  if (timeout.count() > 0) context.set_deadline(std::chrono::system_clock::now() + timeout);
}

SessionIds SlamClient::create_session(const std::string& name, const sensors::SensorConfig& sensors,
                                      TrackingMode mode, const std::string& extend_map_id,
                                      const std::optional<core::SE3>& initial_pose) const {
  v1::CreateSessionRequest req;
  req.set_name(name);
  *req.mutable_sensors() = sensors::to_proto(sensors);
  req.set_mode(mode_to_proto(mode));
  if (!extend_map_id.empty()) {
    req.set_extend_map_id(extend_map_id);
    if (initial_pose) *req.mutable_initial_pose() = sensors::to_proto(*initial_pose);
  }
  grpc::ClientContext ctx;
  prepare(ctx, options_.rpc_timeout);
  v1::CreateSessionResponse resp;
  check_status(stub_->CreateSession(&ctx, req, &resp), "CreateSession");
  if (resp.session_id().empty())
    throw ProtocolError("CreateSession: the server returned an empty session_id");
  return {resp.session_id(), resp.map_id()};
}

v1::SessionStatus SlamClient::get_session(const std::string& session_id) const {
  v1::GetSessionRequest req;
  req.set_session_id(session_id);
  grpc::ClientContext ctx;
  prepare(ctx, options_.rpc_timeout);
  v1::SessionStatus resp;
  check_status(stub_->GetSession(&ctx, req, &resp), "GetSession");
  return resp;
}

std::vector<v1::MapInfo> SlamClient::list_maps() const {
  grpc::ClientContext ctx;
  prepare(ctx, options_.rpc_timeout);
  v1::ListMapsResponse resp;
  check_status(stub_->ListMaps(&ctx, v1::ListMapsRequest(), &resp), "ListMaps");
  return {resp.maps().begin(), resp.maps().end()};
}

ExportResult SlamClient::export_map(const std::string& map_id, v1::ExportFormat format,
                                    const std::string& path, std::uint32_t chunk_bytes) const {
  const std::string part = path + ".part";
  std::ofstream out(part, std::ios::binary | std::ios::trunc);
  if (!out) throw core::InputError(part + ": cannot be written");

  v1::ExportMapRequest req;
  req.set_map_id(map_id);
  req.set_format(format);
  req.set_chunk_bytes(chunk_bytes);
  grpc::ClientContext ctx;
  prepare(ctx, options_.export_timeout);
  auto reader = stub_->ExportMap(&ctx, req);

  ExportResult r;
  std::uint64_t total = 0;
  bool last_seen = false;
  std::string problem;  // set when the stream breaks the contract
  v1::ExportChunk chunk;
  while (problem.empty() && reader->Read(&chunk)) {
    const std::string at = "chunk " + std::to_string(r.chunks);
    if (last_seen) {
      problem = at + " arrived after the last one";
    } else if (r.chunks > 0 && chunk.total_bytes() != total) {
      problem = at + " says total_bytes " + std::to_string(chunk.total_bytes()) +
                ", earlier chunks said " + std::to_string(total);
    } else if (chunk.offset() != r.bytes) {
      problem = at + " starts at offset " + std::to_string(chunk.offset()) + ", expected " +
                std::to_string(r.bytes) + (chunk.offset() > r.bytes ? " (a gap)" : " (an overlap)");
    } else if (chunk.offset() + chunk.data().size() > chunk.total_bytes()) {
      problem = at + " ends at " + std::to_string(chunk.offset() + chunk.data().size()) +
                ", past total_bytes " + std::to_string(chunk.total_bytes());
    } else {
      total = chunk.total_bytes();
      out.write(chunk.data().data(), static_cast<std::streamsize>(chunk.data().size()));
      if (!out) problem = part + ": write failed";
      r.bytes += chunk.data().size();
      last_seen = chunk.last();
    }
    ++r.chunks;
  }
  if (!problem.empty()) ctx.TryCancel();
  const grpc::Status status = reader->Finish();
  out.close();
  const auto fail = [&part](auto&& error) {
    std::remove(part.c_str());
    throw error;
  };
  if (!problem.empty()) fail(ProtocolError("ExportMap: " + problem));
  if (!status.ok()) fail(RpcError("ExportMap", status));
  if (r.chunks == 0) fail(ProtocolError("ExportMap: the stream ended without any chunk"));
  if (!last_seen || r.bytes != total)
    fail(ProtocolError("ExportMap: the stream ended at byte " + std::to_string(r.bytes) + " of " +
                       std::to_string(total) + (last_seen ? "" : " without a last chunk")));
  if (!out) fail(core::InputError(part + ": write failed"));
  if (std::rename(part.c_str(), path.c_str()) != 0)
    fail(core::InputError(path + ": cannot be written (rename from " + part + " failed)"));
  return r;
}

v1::SessionReport SlamClient::finish_session(const std::string& session_id,
                                             std::uint32_t refinement_iterations) const {
  v1::FinishSessionRequest req;
  req.set_session_id(session_id);
  req.set_refinement_iterations(refinement_iterations);
  grpc::ClientContext ctx;
  prepare(ctx, options_.finish_timeout);
  v1::FinishSessionResponse resp;
  check_status(stub_->FinishSession(&ctx, req, &resp), "FinishSession");
  return resp.report();
}

}  // namespace rmgs::client
