// What one StreamSensors call does with its stream once the session is known: each message's
// packets are decoded and validated (sensors::from_proto) and handed to the session; a
// packet that fails is counted by reason and the stream goes on; a message that does not
// parse ends the call with INVALID_ARGUMENT naming its index and what was taken before it.
// SlamService runs it on the gRPC stream; the fuzz target runs it on raw bytes.
#pragma once

#include <grpcpp/support/status.h>

#include <cstdint>
#include <functional>
#include <map>
#include <string>

#include "rmgs/v1/slam.pb.h"
#include "sensors/types.hpp"
#include "service/raw_request.hpp"

namespace rmgs::service {

// Where decoded packets go (a session's Pipeline).
struct PacketSink {
  // Takes a packet; false with `why` when the session refuses it (e.g. its stamp order).
  // May wait while the session's ingest queue is full: that wait is the backpressure.
  std::function<bool(sensors::SensorPacket, std::string* why)> push;
  // Counts a packet that failed decoding, so that the session's status shows it.
  std::function<void(const std::string& why)> count_rejection;
};

// The first message of the stream (it names the session) into `first`: OK, or
// INVALID_ARGUMENT when the stream ends before a message, the message does not parse, or it
// names no session.
grpc::Status read_first_message(SensorRequestStream& stream, v1::StreamSensorsRequest* first);

class SensorIngest {
 public:
  explicit SensorIngest(PacketSink sink) : sink_(std::move(sink)) {}
  // Takes `first` (from read_first_message), then every further message of `stream` until
  // its end, or until `cancelled()` says the call is over. OK with the counts in `resp`, or
  // INVALID_ARGUMENT at the first message that does not parse (the packets before it were
  // taken; the message says how many).
  grpc::Status run(const v1::StreamSensorsRequest& first, SensorRequestStream& stream,
                   const std::function<bool()>& cancelled, v1::StreamSensorsResponse* resp);

  std::uint64_t accepted() const { return accepted_; }
  std::uint64_t rejected() const;

 private:
  void take(const v1::StreamSensorsRequest& msg);
  void reject(const std::string& why);

  PacketSink sink_;
  std::uint64_t accepted_ = 0;
  std::map<std::string, std::uint64_t> rejected_;
};

}  // namespace rmgs::service
