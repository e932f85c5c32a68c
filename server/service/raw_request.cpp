#include "service/raw_request.hpp"

#include <grpcpp/impl/codegen/proto_utils.h>

#include <string>

namespace rmgs::service {

grpc::Status parse_request(const grpc::ByteBuffer& raw, google::protobuf::Message* msg) {
  const std::size_t bytes = raw.Valid() ? raw.Length() : 0;
  grpc::ByteBuffer copy(raw);  // shares the slices; Deserialize clears the copy only
  if (raw.Valid() &&
      grpc::SerializationTraits<google::protobuf::Message>::Deserialize(&copy, msg).ok())
    return grpc::Status::OK;
  return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, "the message (" + std::to_string(bytes) +
                                                              " bytes) does not parse as " +
                                                              msg->GetDescriptor()->full_name());
}

SensorRequestStream::Next SensorRequestStream::next(v1::StreamSensorsRequest* msg) {
  grpc::ByteBuffer raw;
  if (!reader_->Read(&raw)) return Next::kEnd;
  ++messages_;
  last_bytes_ = raw.Valid() ? raw.Length() : 0;
  msg->Clear();
  return parse_request(raw, msg).ok() ? Next::kMessage : Next::kUndecodable;
}

}  // namespace rmgs::service
