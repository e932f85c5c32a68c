// Fuzz target for the gRPC layer of StreamSensors (issue 18): raw client-stream messages as
// gRPC hands them to the server (ByteBuffers), read by SensorRequestStream and taken by
// SensorIngest exactly as SlamService does, into a sink that applies the session's stamp
// order. The input is a sequence of messages, each a little-endian uint16 length and that
// many bytes (a length past the end takes what is left), so any input is a stream.
//
// A bug is: a crash or sanitizer report, an exception, a status other than the one the
// messages call for (OK; INVALID_ARGUMENT for an empty stream, an undecodable or session-less
// first message, or an undecodable later message, naming its index), reading past an
// undecodable message, or counts in the response that disagree with what the sink saw.
#include <grpcpp/grpcpp.h>

#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

#include <google/protobuf/stubs/logging.h>

#include "fuzz_check.hpp"
#include "sensors/packet_error.hpp"
#include "sensors/stream_order.hpp"
#include "service/raw_request.hpp"
#include "service/sensor_ingest.hpp"

namespace {

using namespace rmgs;

std::vector<std::string> split_messages(const std::uint8_t* data, std::size_t size) {
  std::vector<std::string> out;
  std::size_t at = 0;
  while (at < size) {
    std::size_t n = data[at];
    if (at + 1 < size) n |= std::size_t(data[at + 1]) << 8;
    at += 2;
    if (at > size) at = size;
    n = std::min(n, size - at);
    out.emplace_back(reinterpret_cast<const char*>(data + at), n);
    at += n;
  }
  return out;
}

// The client stream: hands out the messages as gRPC would, counting how many were read.
class MessageReader : public grpc::ServerReaderInterface<grpc::ByteBuffer> {
 public:
  explicit MessageReader(const std::vector<std::string>& messages) : messages_(messages) {}
  void SendInitialMetadata() override {}
  bool NextMessageSize(std::uint32_t* size) override {
    if (next_ == messages_.size()) return false;
    *size = std::uint32_t(messages_[next_].size());
    return true;
  }
  bool Read(grpc::ByteBuffer* msg) override {
    if (next_ == messages_.size()) return false;
    grpc::Slice slice(messages_[next_].data(), messages_[next_].size());
    *msg = grpc::ByteBuffer(&slice, 1);
    ++next_;
    return true;
  }
  std::size_t read() const { return next_; }

 private:
  const std::vector<std::string>& messages_;
  std::size_t next_ = 0;
};

// What the messages call for: the index of the first that does not parse (or size()).
std::size_t first_undecodable(const std::vector<std::string>& messages) {
  for (std::size_t i = 0; i < messages.size(); ++i) {
    v1::StreamSensorsRequest m;
    if (!m.ParseFromString(messages[i])) return i;
  }
  return messages.size();
}

void run(const std::vector<std::string>& messages) {
  MessageReader reader(messages);
  service::SensorRequestStream stream(&reader);
  v1::StreamSensorsRequest first;
  const grpc::Status first_status = service::read_first_message(stream, &first);
  const std::size_t bad = first_undecodable(messages);
  if (messages.empty() || bad == 0) {
    FUZZ_REQUIRE(first_status.error_code() == grpc::StatusCode::INVALID_ARGUMENT,
                 first_status.error_message());
    FUZZ_REQUIRE(reader.read() == std::min<std::size_t>(1, messages.size()), "read on");
    return;
  }
  if (first.session_id().empty()) {
    FUZZ_REQUIRE(first_status.error_code() == grpc::StatusCode::INVALID_ARGUMENT,
                 first_status.error_message());
    return;
  }
  FUZZ_REQUIRE(first_status.ok(), first_status.error_message());

  sensors::StreamOrderCheck order;
  std::uint64_t pushed = 0, refused = 0, decode_rejections = 0;
  service::SensorIngest ingest({[&](sensors::SensorPacket p, std::string* why) {
                                  try {
                                    order.check(p);
                                  } catch (const sensors::PacketError& e) {
                                    *why = e.reason();
                                    ++refused;
                                    return false;
                                  }
                                  ++pushed;
                                  return true;
                                },
                                [&](const std::string& why) {
                                  FUZZ_REQUIRE(!why.empty(), "a rejection without a reason");
                                  ++decode_rejections;
                                }});
  v1::StreamSensorsResponse resp;
  const grpc::Status st = ingest.run(
      first, stream, [] { return false; }, &resp);
  FUZZ_REQUIRE(ingest.accepted() == pushed, "accepted != pushed");
  FUZZ_REQUIRE(ingest.rejected() == refused + decode_rejections, "rejected != refusals");
  if (bad < messages.size()) {
    FUZZ_REQUIRE(st.error_code() == grpc::StatusCode::INVALID_ARGUMENT, st.error_message());
    const std::string index = "message " + std::to_string(bad) + " ";
    FUZZ_REQUIRE(st.error_message().find(index) != std::string::npos, st.error_message());
    FUZZ_REQUIRE(reader.read() == bad + 1, "read past the undecodable message");
    return;
  }
  FUZZ_REQUIRE(st.ok(), st.error_message());
  FUZZ_REQUIRE(reader.read() == messages.size(), "stopped before the end");
  std::uint64_t listed = 0;
  for (const auto& r : resp.rejections()) {
    FUZZ_REQUIRE(!r.reason().empty() && r.count() > 0, "an empty rejection entry");
    listed += r.count();
  }
  FUZZ_REQUIRE(resp.accepted() == pushed && resp.rejected() == listed &&
                   listed == refused + decode_rejections,
               "the response's counts");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const bool init = [] {
    google::protobuf::SetLogHandler(nullptr);  // invalid UTF-8 logs at fuzzing rates
    static grpc::internal::GrpcLibraryInitializer grpc_codegen;  // ByteBuffer, Slice
    grpc_codegen.summon();
    return true;
  }();
  (void)init;
  try {
    run(split_messages(data, size));
  } catch (const std::exception& e) {
    fuzz_fail("unexpected exception", e.what());
  }
  return 0;
}
