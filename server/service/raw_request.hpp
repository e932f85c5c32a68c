// Requests as gRPC hands them to SlamWire: raw bytes, parsed here so that a message that does
// not parse is an error the client is told about (see slam_wire.hpp for why).
#pragma once

#include <grpcpp/support/byte_buffer.h>
#include <grpcpp/support/status.h>
#include <grpcpp/support/sync_stream.h>

#include <google/protobuf/message.h>

#include <cstdint>

#include "rmgs/v1/slam.pb.h"

namespace rmgs::service {

// `raw` parsed into `msg`; INVALID_ARGUMENT naming the message type and the size when it does
// not parse (or holds no message at all). `raw` is left as it was.
grpc::Status parse_request(const grpc::ByteBuffer& raw, google::protobuf::Message* msg);

// One StreamSensors call's client stream, a message at a time. Does not own `reader`.
class SensorRequestStream {
 public:
  enum class Next { kMessage, kEnd, kUndecodable };
  explicit SensorRequestStream(grpc::ServerReaderInterface<grpc::ByteBuffer>* reader)
      : reader_(reader) {}
  // The next message into `msg`; kEnd when the client closed the stream (or the call ended);
  // kUndecodable when a message came that is not a StreamSensorsRequest.
  Next next(v1::StreamSensorsRequest* msg);
  // How many messages `next` has taken (decodable or not), and the size of the last one.
  std::uint64_t messages() const { return messages_; }
  std::size_t last_bytes() const { return last_bytes_; }

 private:
  grpc::ServerReaderInterface<grpc::ByteBuffer>* reader_;
  std::uint64_t messages_ = 0;
  std::size_t last_bytes_ = 0;
};

}  // namespace rmgs::service
