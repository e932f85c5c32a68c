#include "service/sensor_ingest.hpp"

#include "core/log.hpp"
#include "sensors/packet_error.hpp"
#include "sensors/proto_conversion.hpp"

namespace rmgs::service {
namespace {

grpc::Status invalid(const std::string& what) {
  return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, what);
}

std::string undecodable(const SensorRequestStream& stream) {
  return "StreamSensors: message " + std::to_string(stream.messages() - 1) + " of the stream (" +
         std::to_string(stream.last_bytes()) +
         " bytes) does not parse as rmgs.v1.StreamSensorsRequest";
}

}  // namespace

grpc::Status read_first_message(SensorRequestStream& stream, v1::StreamSensorsRequest* first) {
  switch (stream.next(first)) {
    case SensorRequestStream::Next::kEnd:
      return invalid(
          "StreamSensors: the stream ended before its first message (which names the session); "
          "nothing was taken");
    case SensorRequestStream::Next::kUndecodable:
      return invalid(undecodable(stream) + "; nothing was taken");
    case SensorRequestStream::Next::kMessage:
      break;
  }
  if (first->session_id().empty())
    return invalid("StreamSensors: session_id: required in the first message");
  return grpc::Status::OK;
}

std::uint64_t SensorIngest::rejected() const {
  std::uint64_t n = 0;
  for (const auto& [why, count] : rejected_)
    n += count;
  return n;
}

void SensorIngest::reject(const std::string& why) {
  sink_.count_rejection(why);
  ++rejected_[why];
}

void SensorIngest::take(const v1::StreamSensorsRequest& msg) {
  // A refusal by the session is already counted there; only the call's tally is kept here.
  const auto push = [&](sensors::SensorPacket packet) {
    std::string why;
    if (sink_.push(std::move(packet), &why))
      ++accepted_;
    else
      ++rejected_[why];
  };
  for (const v1::SensorPacket& p : msg.packets()) {
    try {
      switch (p.payload_case()) {
        case v1::SensorPacket::kImu:
          for (const sensors::ImuSample& i : sensors::from_proto(p.imu()))
            push(i);
          break;
        case v1::SensorPacket::kLidar:
          push(sensors::from_proto(p.lidar()));
          break;
        case v1::SensorPacket::kImage:
          push(sensors::from_proto(p.image()));
          break;
        default:
          reject("packet: no payload");
      }
    } catch (const sensors::PacketError& e) {
      reject(e.reason());
      spdlog::debug("StreamSensors: rejected: {}", e.what());
    }
  }
}

grpc::Status SensorIngest::run(const v1::StreamSensorsRequest& first, SensorRequestStream& stream,
                               const std::function<bool()>& cancelled,
                               v1::StreamSensorsResponse* resp) {
  v1::StreamSensorsRequest msg = first;
  for (;;) {
    take(msg);
    if (cancelled()) break;
    const SensorRequestStream::Next next = stream.next(&msg);
    if (next == SensorRequestStream::Next::kEnd) break;
    if (next == SensorRequestStream::Next::kUndecodable)
      return invalid(undecodable(stream) + "; the " + std::to_string(stream.messages() - 1) +
                     " messages before it were taken (" + std::to_string(accepted_) +
                     " packets accepted, " + std::to_string(rejected()) + " rejected)");
  }
  resp->set_accepted(accepted_);
  for (const auto& [why, n] : rejected_) {
    auto* r = resp->add_rejections();
    r->set_reason(why);
    r->set_count(n);
  }
  resp->set_rejected(rejected());
  return grpc::Status::OK;
}

}  // namespace rmgs::service
