#include "service/slam_wire.hpp"

#include <grpcpp/impl/codegen/method_handler.h>
#include <grpcpp/impl/codegen/proto_utils.h>
#include <grpcpp/impl/codegen/rpc_service_method.h>

#include <google/protobuf/descriptor.h>

#include <map>
#include <stdexcept>
#include <string>

#include "core/remote_text.hpp"

namespace rmgs::service {
namespace {

using grpc::internal::RpcMethod;

const google::protobuf::ServiceDescriptor& slam_descriptor() {
  const auto* d = v1::CreateSessionRequest::descriptor()->file()->FindServiceByName("Slam");
  if (!d) throw std::logic_error("slam.proto declares no service Slam");
  return *d;
}

// The proto's method `name`, checked to have the streaming kind `kind`; its gRPC path.
std::string checked_method_path(const char* name, RpcMethod::RpcType kind) {
  const google::protobuf::MethodDescriptor* m = slam_descriptor().FindMethodByName(name);
  if (!m) throw std::logic_error(std::string("slam.proto has no method ") + name);
  const RpcMethod::RpcType declared =
      m->client_streaming()
          ? (m->server_streaming() ? RpcMethod::BIDI_STREAMING : RpcMethod::CLIENT_STREAMING)
          : (m->server_streaming() ? RpcMethod::SERVER_STREAMING : RpcMethod::NORMAL_RPC);
  if (declared != kind)
    throw std::logic_error(std::string("slam.proto's ") + name + " streams otherwise than served");
  return "/" + slam_descriptor().full_name() + "/" + name;
}

}  // namespace

const char* SlamWire::method_path(const char* name, int kind) {
  // RpcMethod keeps the pointer: the strings live as long as the service.
  return method_paths_.emplace_back(checked_method_path(name, RpcMethod::RpcType(kind))).c_str();
}

grpc::Status for_remote(const grpc::Status& st) {
  if (st.ok()) return st;
  return grpc::Status(st.error_code(), core::without_paths(st.error_message()),
                      core::without_paths(st.error_details()));
}

SlamWire::SlamWire() {
  add_unary("CreateSession", &SlamWire::CreateSession);
  add_stream_sensors();
  add_server_streaming("WatchSession", &SlamWire::WatchSession);
  add_unary("FinishSession", &SlamWire::FinishSession);
  add_unary("GetSession", &SlamWire::GetSession);
  add_unary("ListMaps", &SlamWire::ListMaps);
  add_server_streaming("ExportMap", &SlamWire::ExportMap);
  if (slam_descriptor().method_count() != 7)
    throw std::logic_error("slam.proto's Slam has methods that rmgs-server does not serve");
}

template <class Request, class Response>
void SlamWire::add_unary(const char* name,
                         grpc::Status (SlamWire::*method)(grpc::ServerContext*, const Request*,
                                                          Response*)) {
  AddMethod(new grpc::internal::RpcServiceMethod(
      method_path(name, RpcMethod::NORMAL_RPC), RpcMethod::NORMAL_RPC,
      new grpc::internal::RpcMethodHandler<SlamWire, grpc::ByteBuffer, Response>(
          [method](SlamWire* self, grpc::ServerContext* ctx, const grpc::ByteBuffer* raw,
                   Response* resp) {
            if (grpc::Status st = self->admit(ctx); !st.ok()) return st;
            Request req;
            if (grpc::Status st = parse_request(*raw, &req); !st.ok()) return st;
            return for_remote((self->*method)(ctx, &req, resp));
          },
          this)));
}

template <class Request, class Response>
void SlamWire::add_server_streaming(
    const char* name, grpc::Status (SlamWire::*method)(grpc::ServerContext*, const Request*,
                                                       grpc::ServerWriter<Response>*)) {
  AddMethod(new grpc::internal::RpcServiceMethod(
      method_path(name, RpcMethod::SERVER_STREAMING), RpcMethod::SERVER_STREAMING,
      new grpc::internal::ServerStreamingHandler<SlamWire, grpc::ByteBuffer, Response>(
          [method](SlamWire* self, grpc::ServerContext* ctx, const grpc::ByteBuffer* raw,
                   grpc::ServerWriter<Response>* writer) {
            if (grpc::Status st = self->admit(ctx); !st.ok()) return st;
            Request req;
            if (grpc::Status st = parse_request(*raw, &req); !st.ok()) return st;
            return for_remote((self->*method)(ctx, &req, writer));
          },
          this)));
}

void SlamWire::add_stream_sensors() {
  AddMethod(new grpc::internal::RpcServiceMethod(
      method_path("StreamSensors", RpcMethod::CLIENT_STREAMING), RpcMethod::CLIENT_STREAMING,
      new grpc::internal::ClientStreamingHandler<SlamWire, grpc::ByteBuffer,
                                                 v1::StreamSensorsResponse>(
          [](SlamWire* self, grpc::ServerContext* ctx, grpc::ServerReader<grpc::ByteBuffer>* reader,
             v1::StreamSensorsResponse* resp) {
            if (grpc::Status st = self->admit(ctx); !st.ok()) return st;
            SensorRequestStream stream(reader);
            return for_remote(self->StreamSensors(ctx, stream, resp));
          },
          this)));
}

}  // namespace rmgs::service
