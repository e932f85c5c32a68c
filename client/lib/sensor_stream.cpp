#include "lib/sensor_stream.hpp"

#include <grpcpp/client_context.h>

#include <stdexcept>

#include "lib/rpc_error.hpp"
#include "sensors/proto_conversion.hpp"

namespace rmgs::client {

struct SensorStream::Call {
  grpc::ClientContext context;
  v1::StreamSensorsResponse response;
  std::unique_ptr<grpc::ClientWriterInterface<v1::StreamSensorsRequest>> writer;
};

SensorStream::SensorStream(const SlamClient& client, std::string session_id, StreamOptions options)
    : session_id_(std::move(session_id)), options_(options), call_(std::make_unique<Call>()) {
  if (options_.max_packets_per_message == 0) options_.max_packets_per_message = 1;
  client.prepare(call_->context, std::chrono::milliseconds(0));
  call_->writer = client.stub().StreamSensors(&call_->context, &call_->response);
}

SensorStream::~SensorStream() {
  if (closed_) return;
  call_->context.TryCancel();
  call_->writer->Finish();  // status CANCELLED, ignored: the caller gave up the stream
}

void SensorStream::push(const sensors::SensorPacket& packet) {
  if (closed_) throw std::logic_error("SensorStream::push after close");
  if (const auto* s = std::get_if<sensors::ImuSample>(&packet)) {
    // Append to the pending ImuBatch when the message ends with one of the same unit.
    const v1::ImuBatch one = sensors::to_proto(std::vector<sensors::ImuSample>{*s});
    const std::size_t bytes = one.samples(0).ByteSizeLong() + 3;  // + field tag and length
    if (pending_packets_ > 0 && pending_bytes_ + bytes <= options_.max_bytes_per_message) {
      auto* last = pending_.mutable_packets(pending_.packets_size() - 1);
      if (last->has_imu() && last->imu().accel_unit() == one.accel_unit()) {
        *last->mutable_imu()->add_samples() = one.samples(0);
        pending_bytes_ += bytes;
        ++pending_packets_;
        ++stats_.packets;
        if (pending_packets_ >= options_.max_packets_per_message ||
            std::chrono::steady_clock::now() - pending_since_ >= options_.max_delay)
          send_pending();
        return;
      }
    }
    v1::SensorPacket p;
    *p.mutable_imu() = one;
    const std::size_t size = p.ByteSizeLong();
    add(std::move(p), size);
    return;
  }
  v1::SensorPacket p;
  if (const auto* l = std::get_if<sensors::LidarScan>(&packet))
    *p.mutable_lidar() = sensors::to_proto(*l);
  else
    *p.mutable_image() = sensors::to_proto(std::get<sensors::CameraImage>(packet));
  const std::size_t size = p.ByteSizeLong();
  add(std::move(p), size);
}

void SensorStream::add(v1::SensorPacket&& packet, std::size_t bytes) {
  if (pending_packets_ > 0 && pending_bytes_ + bytes > options_.max_bytes_per_message)
    send_pending();
  if (pending_packets_ == 0) pending_since_ = std::chrono::steady_clock::now();
  *pending_.add_packets() = std::move(packet);
  pending_bytes_ += bytes;
  ++pending_packets_;
  ++stats_.packets;
  if (pending_packets_ >= options_.max_packets_per_message ||
      pending_bytes_ >= options_.max_bytes_per_message ||
      std::chrono::steady_clock::now() - pending_since_ >= options_.max_delay)
    send_pending();
}

void SensorStream::flush() {
  if (closed_) throw std::logic_error("SensorStream::flush after close");
  if (pending_packets_ > 0) send_pending();
}

void SensorStream::send_pending() {
  if (stats_.messages == 0) pending_.set_session_id(session_id_);
  const std::size_t bytes = pending_.ByteSizeLong();
  const auto t0 = std::chrono::steady_clock::now();
  const bool ok = call_->writer->Write(pending_);
  stats_.blocked += std::chrono::steady_clock::now() - t0;
  if (!ok) fail_after_write();
  ++stats_.messages;
  stats_.bytes += bytes;
  pending_.Clear();
  pending_packets_ = 0;
  pending_bytes_ = 0;
}

void SensorStream::fail_after_write() {
  // Write fails only when the call is over; Finish says why.
  closed_ = true;
  const grpc::Status status = call_->writer->Finish();
  if (!status.ok()) throw RpcError("StreamSensors", status);
  throw ProtocolError("StreamSensors: the server ended the stream (status OK) before the client");
}

v1::StreamSensorsResponse SensorStream::close() {
  if (closed_) throw std::logic_error("SensorStream::close called twice");
  if (pending_packets_ > 0 || stats_.messages == 0) send_pending();
  closed_ = true;
  call_->writer->WritesDone();
  const grpc::Status status = call_->writer->Finish();
  check_status(status, "StreamSensors");
  return call_->response;
}

}  // namespace rmgs::client
