// The rmgs.v1.Slam service as gRPC serves it, in place of protoc's generated
// v1::Slam::Service: the same seven methods, registered by hand with gRPC's own method
// handlers, but every request arrives as raw bytes and is parsed here. gRPC's typed
// handlers cannot tell a client-stream message that does not parse from the end of the
// stream (ServerReader::Read returns false for both), so a client with a broken or
// mismatched serializer would get OK for data that was never taken; and a unary request that
// does not parse would fail as INTERNAL with an empty message. Here:
// - a unary or server-streaming request that does not parse: INVALID_ARGUMENT naming the
//   message type;
// - StreamSensors: its handler reads the stream through SensorRequestStream
//   (raw_request.hpp), which tells a message that does not parse from the end;
// - every status leaves with core::without_paths applied (no server-side paths).
// The constructor checks the methods against the proto's descriptor (names and streaming
// kinds), so a change of slam.proto that this file misses fails at start, not at a call.
#pragma once

#include <grpcpp/grpcpp.h>

#include <cstdint>
#include <deque>
#include <string>

#include "rmgs/v1/slam.pb.h"
#include "service/raw_request.hpp"

namespace rmgs::service {

class SlamWire : public grpc::Service {
 public:
  // Registers the methods; std::logic_error when they disagree with slam.proto.
  SlamWire();
  ~SlamWire() override = default;

 protected:
  // Whether the call may go on (e.g. its token); asked before the request is parsed, so a
  // caller that may not call learns nothing from how its bytes are read.
  virtual grpc::Status admit(const grpc::ServerContext* ctx) const = 0;
  virtual grpc::Status CreateSession(grpc::ServerContext* ctx, const v1::CreateSessionRequest* req,
                                     v1::CreateSessionResponse* resp) = 0;
  virtual grpc::Status StreamSensors(grpc::ServerContext* ctx, SensorRequestStream& stream,
                                     v1::StreamSensorsResponse* resp) = 0;
  virtual grpc::Status WatchSession(grpc::ServerContext* ctx, const v1::WatchSessionRequest* req,
                                    grpc::ServerWriter<v1::SessionUpdate>* writer) = 0;
  virtual grpc::Status FinishSession(grpc::ServerContext* ctx, const v1::FinishSessionRequest* req,
                                     v1::FinishSessionResponse* resp) = 0;
  virtual grpc::Status GetSession(grpc::ServerContext* ctx, const v1::GetSessionRequest* req,
                                  v1::SessionStatus* resp) = 0;
  virtual grpc::Status ListMaps(grpc::ServerContext* ctx, const v1::ListMapsRequest* req,
                                v1::ListMapsResponse* resp) = 0;
  virtual grpc::Status ExportMap(grpc::ServerContext* ctx, const v1::ExportMapRequest* req,
                                 grpc::ServerWriter<v1::ExportChunk>* writer) = 0;

 private:
  template <class Request, class Response>
  void add_unary(const char* name,
                 grpc::Status (SlamWire::*method)(grpc::ServerContext*, const Request*, Response*));
  template <class Request, class Response>
  void add_server_streaming(const char* name,
                            grpc::Status (SlamWire::*method)(grpc::ServerContext*, const Request*,
                                                             grpc::ServerWriter<Response>*));
  void add_stream_sensors();
  // The gRPC path of slam.proto's method `name` (kind: grpc::internal::RpcMethod::RpcType).
  const char* method_path(const char* name, int kind);

  std::deque<std::string> method_paths_;
};

// `st` with its message and details stripped of server-side paths (core::without_paths).
grpc::Status for_remote(const grpc::Status& st);

}  // namespace rmgs::service
