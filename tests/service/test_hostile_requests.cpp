// Issue 18 item 1: what a client with a broken or mismatched serializer gets. Raw bytes go to
// every method of the Slam service through gRPC's own byte-buffer calls (no generated stub
// on the client): a stream that sends nothing, or whose messages do not parse, fails with
// INVALID_ARGUMENT instead of OK; a unary or server-streaming request that does not parse is
// INVALID_ARGUMENT naming its type. And errors name no server-side path, and what a client
// sizes (names, export chunks) is bounded.
#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/impl/codegen/client_unary_call.h>
#include <grpcpp/impl/codegen/sync_stream.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "service_fixture.hpp"

namespace {

using namespace rmgs;
using namespace rmgs_service_test;
using grpc::internal::RpcMethod;

grpc::ByteBuffer bytes_of(const std::string& s) {
  grpc::Slice slice(s.data(), s.size());
  return grpc::ByteBuffer(&slice, 1);
}

const std::string kGarbage("\xff\xff\xff\xff\x0f\x01\x02", 7);  // wire type 7: never parses
const std::string kTruncated("\x0a\x40short", 7);               // a length that runs past the end

class RawCallsTest : public ServiceFixture {
 protected:
  void start_raw() {
    start("");
    channel_ = grpc::CreateChannel(address(), grpc::InsecureChannelCredentials());
  }
  std::string address() const { return "127.0.0.1:" + std::to_string(port_); }

  // One StreamSensors call of the given raw messages.
  grpc::Status stream(const std::vector<std::string>& messages) {
    grpc::ClientContext ctx;
    grpc::ByteBuffer resp;
    const RpcMethod method("/rmgs.v1.Slam/StreamSensors", RpcMethod::CLIENT_STREAMING);
    std::unique_ptr<grpc::ClientWriter<grpc::ByteBuffer>> w(
        grpc::internal::ClientWriterFactory<grpc::ByteBuffer>::Create(channel_.get(), method, &ctx,
                                                                      &resp));
    for (const std::string& m : messages)
      if (!w->Write(bytes_of(m))) break;  // the server ended the call
    w->WritesDone();
    return w->Finish();
  }
  grpc::Status unary(const std::string& name, const std::string& request) {
    grpc::ClientContext ctx;
    grpc::ByteBuffer resp;
    return grpc::internal::BlockingUnaryCall<grpc::ByteBuffer, grpc::ByteBuffer>(
        channel_.get(), RpcMethod(("/rmgs.v1.Slam/" + name).c_str(), RpcMethod::NORMAL_RPC), &ctx,
        bytes_of(request), &resp);
  }
  grpc::Status server_streaming(const std::string& name, const std::string& request) {
    grpc::ClientContext ctx;
    const std::string path = "/rmgs.v1.Slam/" + name;
    std::unique_ptr<grpc::ClientReader<grpc::ByteBuffer>> r(
        grpc::internal::ClientReaderFactory<grpc::ByteBuffer>::Create(
            channel_.get(), RpcMethod(path.c_str(), RpcMethod::SERVER_STREAMING), &ctx,
            bytes_of(request)));
    grpc::ByteBuffer msg;
    while (r->Read(&msg)) {
    }
    return r->Finish();
  }
  std::string first_message(const std::string& session, std::int64_t stamp = kT0) {
    v1::StreamSensorsRequest m;
    m.set_session_id(session);
    *m.add_packets() = imu(stamp);
    return m.SerializeAsString();
  }
  std::string more_imu(std::int64_t stamp) {
    v1::StreamSensorsRequest m;
    *m.add_packets() = imu(stamp);
    return m.SerializeAsString();
  }

  static constexpr std::int64_t kT0 = 1'700'000'000'000'000'000;
  std::shared_ptr<grpc::Channel> channel_;
};

TEST_F(RawCallsTest, AStreamThatSendsNothingIsInvalidNotOk) {
  start_raw();
  const grpc::Status st = stream({});
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << st.error_message();
  EXPECT_NE(st.error_message().find("before its first message"), std::string::npos)
      << st.error_message();
}

TEST_F(RawCallsTest, AFirstMessageThatDoesNotParseIsInvalid) {
  start_raw();
  for (const std::string& bad : {kGarbage, kTruncated}) {
    const grpc::Status st = stream({bad});
    EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << st.error_message();
    EXPECT_NE(st.error_message().find("message 0 "), std::string::npos) << st.error_message();
  }
  // Parses, but names no session.
  const grpc::Status st = stream({more_imu(kT0)});
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << st.error_message();
  EXPECT_NE(st.error_message().find("session_id"), std::string::npos) << st.error_message();
}

TEST_F(RawCallsTest, AMessageThatDoesNotParseMidStreamFailsTheCallNamingItsIndex) {
  start_raw();
  const std::string id = create();
  const grpc::Status st =
      stream({first_message(id), more_imu(kT0 + 5'000'000), kTruncated, more_imu(kT0 + 9'000'000)});
  ASSERT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << st.error_message();
  EXPECT_NE(st.error_message().find("message 2 "), std::string::npos) << st.error_message();
  EXPECT_NE(st.error_message().find("2 packets accepted"), std::string::npos) << st.error_message();
  // What came before it was taken; nothing after it.
  EXPECT_EQ(get(id).packets_accepted(), 2u);
  // The session goes on: a new stream continues it.
  EXPECT_TRUE(stream({first_message(id, kT0 + 20'000'000)}).ok());
  EXPECT_EQ(get(id).packets_accepted(), 3u);
}

TEST_F(RawCallsTest, ARequestThatDoesNotParseIsInvalidArgumentNamingItsType) {
  start_raw();
  const std::vector<std::pair<std::string, std::string>> unaries = {
      {"CreateSession", "rmgs.v1.CreateSessionRequest"},
      {"FinishSession", "rmgs.v1.FinishSessionRequest"},
      {"GetSession", "rmgs.v1.GetSessionRequest"},
      {"ListMaps", "rmgs.v1.ListMapsRequest"}};
  for (const auto& [name, type] : unaries) {
    for (const std::string& bad : {kGarbage, kTruncated}) {
      const grpc::Status st = unary(name, bad);
      EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << name;
      EXPECT_NE(st.error_message().find(type), std::string::npos) << st.error_message();
    }
  }
  for (const auto& [name, type] : std::vector<std::pair<std::string, std::string>>{
           {"WatchSession", "rmgs.v1.WatchSessionRequest"},
           {"ExportMap", "rmgs.v1.ExportMapRequest"}}) {
    const grpc::Status st = server_streaming(name, kTruncated);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << name;
    EXPECT_NE(st.error_message().find(type), std::string::npos) << st.error_message();
  }
  // The same bytes as a valid request still work: ListMaps of an empty store.
  EXPECT_TRUE(unary("ListMaps", "").ok());
}

TEST_F(RawCallsTest, ErrorsNameNoServerPath) {
  start_raw();
  const std::string dir = dir_.string();
  v1::ExportMapRequest ex;
  ex.set_map_id("map-404");
  ex.set_format(v1::EXPORT_FORMAT_PLY);
  grpc::Status st = server_streaming("ExportMap", ex.SerializeAsString());
  EXPECT_EQ(st.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(st.error_message().find(dir), std::string::npos) << st.error_message();
  EXPECT_EQ(st.error_message().find("rmgs.db"), std::string::npos) << st.error_message();

  v1::CreateSessionRequest cr;
  cr.set_name("x");
  *cr.mutable_sensors() = lidar_rig();
  cr.set_extend_map_id("map-404");
  st = unary("CreateSession", cr.SerializeAsString());
  EXPECT_EQ(st.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(st.error_message().find(dir), std::string::npos) << st.error_message();

  // A server-side failure that names the file internally: the export's temporary file
  // cannot be made (its folder is now a plain file).
  v1::CreateSessionRequest ok;
  ok.set_name("m");
  *ok.mutable_sensors() = lidar_rig();
  ASSERT_TRUE(unary("CreateSession", ok.SerializeAsString()).ok());
  std::filesystem::remove_all(dir_ / "sessions");
  std::ofstream(dir_ / "sessions") << "not a folder";
  ex.set_map_id("map-1");
  st = server_streaming("ExportMap", ex.SerializeAsString());
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INTERNAL) << st.error_message();
  EXPECT_EQ(st.error_message().find(dir), std::string::npos) << st.error_message();
  EXPECT_NE(st.error_message().find("<server path>"), std::string::npos) << st.error_message();
}

TEST_F(RawCallsTest, NamesAreBoundedAndSingleLine) {
  start_raw();
  v1::CreateSessionRequest cr;
  *cr.mutable_sensors() = lidar_rig();
  cr.set_name(std::string(257, 'n'));
  grpc::Status st = unary("CreateSession", cr.SerializeAsString());
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << st.error_message();
  cr.set_name("walk\nERROR forged log line");
  st = unary("CreateSession", cr.SerializeAsString());
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << st.error_message();
  cr.set_name(std::string(256, 'n'));
  EXPECT_TRUE(unary("CreateSession", cr.SerializeAsString()).ok());
}

TEST_F(RawCallsTest, AnExportChunkSizeIsBoundedByTheServer) {
  start_raw();
  v1::CreateSessionRequest cr;
  cr.set_name("m");
  *cr.mutable_sensors() = lidar_rig();
  ASSERT_TRUE(unary("CreateSession", cr.SerializeAsString()).ok());
  v1::ExportMapRequest ex;
  ex.set_map_id("map-1");
  ex.set_format(v1::EXPORT_FORMAT_TUM);
  ex.set_chunk_bytes(std::numeric_limits<std::uint32_t>::max());  // 4 GiB asked
  grpc::ClientContext ctx;
  v1::ExportChunk chunk;
  auto reader = stub_->ExportMap(&ctx, ex);
  std::uint64_t chunks = 0;
  while (reader->Read(&chunk)) {
    EXPECT_LE(chunk.data().size(), 4u << 20);
    ++chunks;
  }
  const grpc::Status st = reader->Finish();
  EXPECT_TRUE(st.ok()) << st.error_message();
  EXPECT_GE(chunks, 1u);
}

}  // namespace
