// SensorStream against the in-process fake: batching, order, session id, backpressure,
// server-side failure.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>

#include "fake_slam.hpp"
#include "lib/rpc_error.hpp"
#include "lib/sensor_stream.hpp"
#include "lib/slam_client.hpp"
#include "sensors/proto_conversion.hpp"

namespace rmgs::client {
namespace {

using test::FakeServer;
using test::FakeSlam;

ClientOptions options_for(const FakeServer& server) {
  ClientOptions o;
  o.target = server.target();
  return o;
}

sensors::ImuSample imu(core::TimeNs t) {
  sensors::ImuSample s;
  s.stamp = t;
  s.gyro = {0.01, 0.02, 0.03};
  s.accel = {0, 0, 1};
  s.unit = sensors::AccelUnit::kG;
  return s;
}

sensors::LidarScan scan(core::TimeNs t, std::size_t points) {
  sensors::LidarScan s;
  s.stamp = t;
  s.frame_id = "livox";
  s.points.resize(points);
  for (std::size_t i = 0; i < points; ++i) {
    s.points[i].x = static_cast<float>(i);
    s.points[i].offset_ns = static_cast<std::uint32_t>(i * 1000);
  }
  return s;
}

sensors::CameraImage image(core::TimeNs t) {
  sensors::CameraImage c;
  c.stamp = t;
  c.encoding = sensors::ImageEncoding::kJpeg;
  c.width = 4;
  c.height = 2;
  c.data = {0xFF, 0xD8, 0xFF, 0xE0, 1, 2, 3, 0xFF, 0xD9};
  return c;
}

// The packets of the received messages, in order, as (kind, stamp); IMU batches unrolled.
std::vector<std::pair<int, core::TimeNs>> unroll(const std::vector<v1::StreamSensorsRequest>& ms) {
  std::vector<std::pair<int, core::TimeNs>> out;
  for (const auto& m : ms)
    for (const auto& p : m.packets()) {
      if (p.has_imu()) {
        for (const auto& s : sensors::from_proto(p.imu()))
          out.emplace_back(0, s.stamp);
      } else if (p.has_lidar()) {
        out.emplace_back(1, sensors::from_proto(p.lidar()).stamp);
      } else {
        out.emplace_back(2, sensors::from_proto(p.image()).stamp);
      }
    }
  return out;
}

std::size_t packets_in(const v1::StreamSensorsRequest& m) {
  std::size_t n = 0;
  for (const auto& p : m.packets())
    n += p.has_imu() ? static_cast<std::size_t>(p.imu().samples_size()) : 1;
  return n;
}

TEST(SensorStream, BatchesPacketsInOrderWithTheSessionIdFirst) {
  FakeSlam fake;
  FakeServer server(&fake);
  const SlamClient client(options_for(server));
  StreamOptions so;
  so.max_packets_per_message = 16;
  so.max_delay = std::chrono::hours(1);  // only the count limit cuts messages here
  std::vector<std::pair<int, core::TimeNs>> sent;
  {
    SensorStream stream(client, "s-1", so);
    core::TimeNs t = 1'700'000'000'000'000'000;
    for (int i = 0; i < 1000; ++i) {
      t += 5'000'000;
      if (i % 20 == 10) {
        stream.push(scan(t, 100));
        sent.emplace_back(1, t);
      } else if (i % 20 == 15) {
        stream.push(image(t));
        sent.emplace_back(2, t);
      } else {
        stream.push(imu(t));
        sent.emplace_back(0, t);
      }
    }
    EXPECT_EQ(stream.stats().packets, 1000u);
    const v1::StreamSensorsResponse r = stream.close();
    EXPECT_TRUE(stream.closed());
    EXPECT_EQ(r.accepted(), 1000u);  // the fake counts what it read
    EXPECT_EQ(r.rejected(), 1u);
    ASSERT_EQ(r.rejections_size(), 1);
    EXPECT_EQ(r.rejections(0).reason(), "imu: stamp went backwards");
    EXPECT_EQ(stream.stats().messages, 1000u / 16 + 1);
  }
  const auto messages = fake.stream_messages();
  ASSERT_EQ(messages.size(), 1000u / 16 + 1);
  EXPECT_EQ(messages[0].session_id(), "s-1");
  for (std::size_t i = 0; i < messages.size(); ++i)
    EXPECT_LE(packets_in(messages[i]), 16u) << "message " << i;
  EXPECT_EQ(packets_in(messages[0]), 16u);
  // Consecutive IMU samples share one ImuBatch packet.
  EXPECT_LT(messages[0].packets_size(), 16);
  EXPECT_EQ(unroll(messages), sent);
}

TEST(SensorStream, ByteLimitSendsLargePacketsAlone) {
  FakeSlam fake;
  FakeServer server(&fake);
  const SlamClient client(options_for(server));
  StreamOptions so;
  so.max_bytes_per_message = 64 * 1024;
  so.max_delay = std::chrono::hours(1);
  SensorStream stream(client, "s-2", so);
  core::TimeNs t = 1'000'000'000;
  for (int i = 0; i < 5; ++i) {
    stream.push(imu(t += 1000));
    stream.push(scan(t += 1000, 5000));  // 120 kB: over the limit by itself
  }
  stream.close();
  const auto messages = fake.stream_messages();
  for (const auto& m : messages) {
    const bool has_big = std::any_of(m.packets().begin(), m.packets().end(),
                                     [](const v1::SensorPacket& p) { return p.has_lidar(); });
    if (has_big) {
      EXPECT_EQ(m.packets_size(), 1);
    }
  }
  EXPECT_EQ(unroll(messages).size(), 10u);
  EXPECT_EQ(messages[0].session_id(), "s-2");
}

TEST(SensorStream, MaxDelaySendsAStaleMessageAtTheNextPush) {
  FakeSlam fake;
  FakeServer server(&fake);
  const SlamClient client(options_for(server));
  StreamOptions so;
  so.max_delay = std::chrono::milliseconds(30);
  SensorStream stream(client, "s", so);
  stream.push(imu(1000));
  EXPECT_EQ(stream.stats().messages, 0u);
  std::this_thread::sleep_for(std::chrono::milliseconds(40));
  stream.push(imu(2000));
  EXPECT_EQ(stream.stats().messages, 1u);
  stream.flush();
  EXPECT_EQ(stream.stats().messages, 1u);  // nothing pending: no message
  stream.push(imu(3000));
  stream.flush();
  EXPECT_EQ(stream.stats().messages, 2u);
  stream.close();
  EXPECT_EQ(fake.stream_messages().size(), 2u);
}

TEST(SensorStream, EmptyStreamStillNamesTheSession) {
  FakeSlam fake;
  FakeServer server(&fake);
  const SlamClient client(options_for(server));
  SensorStream stream(client, "s-empty");
  const auto r = stream.close();
  EXPECT_EQ(r.accepted(), 0u);
  const auto messages = fake.stream_messages();
  ASSERT_EQ(messages.size(), 1u);
  EXPECT_EQ(messages[0].session_id(), "s-empty");
  EXPECT_EQ(messages[0].packets_size(), 0);
  EXPECT_THROW(stream.close(), std::logic_error);
  EXPECT_THROW(stream.push(imu(1)), std::logic_error);
}

TEST(SensorStream, SlowServerBlocksPushWithBoundedBacklog) {
  FakeSlam fake;
  fake.read_delay = std::chrono::milliseconds(25);
  FakeServer server(&fake);
  const SlamClient client(options_for(server));
  StreamOptions so;
  so.max_packets_per_message = 1;  // one 480 kB scan per message
  SensorStream stream(client, "s-slow", so);
  constexpr int kMessages = 60;
  const sensors::LidarScan big = scan(1, 20'000);
  int max_backlog = 0;  // messages sent but not yet read by the server
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < kMessages; ++i) {
    sensors::LidarScan s = big;
    s.stamp = 1'000'000 + i;
    stream.push(s);
    max_backlog = std::max(max_backlog,
                           static_cast<int>(stream.stats().messages) - fake.messages_read.load());
  }
  const double push_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  stream.close();
  // 60 messages at 25 ms each take the server 1.5 s; without backpressure the pushes would
  // return in a fraction of that (28 MB into memory).
  EXPECT_GT(push_s, 0.5) << "push never blocked";
  EXPECT_GT(stream.stats().blocked.count(), 0);
  EXPECT_LE(max_backlog, 20) << "the client ran ahead of the server by " << max_backlog
                             << " messages of 480 kB";
  EXPECT_EQ(fake.messages_read.load(), kMessages);
  std::printf("slow server: pushes took %.2f s, blocked %.2f s, max backlog %d messages\n", push_s,
              std::chrono::duration<double>(stream.stats().blocked).count(), max_backlog);
}

TEST(SensorStream, ServerEndingTheCallSurfacesItsStatus) {
  FakeSlam fake;
  fake.stream_fail_after = 3;
  FakeServer server(&fake);
  const SlamClient client(options_for(server));
  StreamOptions so;
  so.max_packets_per_message = 1;
  SensorStream stream(client, "s-done", so);
  bool thrown = false;
  try {
    for (int i = 0; i < 100'000; ++i)
      stream.push(scan(1'000'000 + i, 1000));
    stream.close();
  } catch (const RpcError& e) {
    thrown = true;
    EXPECT_EQ(e.code(), grpc::StatusCode::FAILED_PRECONDITION);
    EXPECT_STREQ(e.what(), "StreamSensors: FAILED_PRECONDITION: session is finished");
  }
  EXPECT_TRUE(thrown);
  EXPECT_TRUE(stream.closed());
}

TEST(SensorStream, MissingTokenFailsTheStream) {
  FakeSlam fake;
  fake.token = "t";
  FakeServer server(&fake);
  const SlamClient client(options_for(server));
  SensorStream stream(client, "s");
  stream.push(imu(5));
  try {
    stream.close();
    FAIL() << "no exception";
  } catch (const RpcError& e) {
    EXPECT_EQ(e.code(), grpc::StatusCode::UNAUTHENTICATED);
  }
}

TEST(SensorStream, DestroyingAnOpenStreamCancelsIt) {
  FakeSlam fake;
  FakeServer server(&fake);
  const SlamClient client(options_for(server));
  {
    SensorStream stream(client, "s");
    stream.push(imu(5));
    stream.flush();
  }  // no close(): cancelled, nothing thrown
  SUCCEED();
}

}  // namespace
}  // namespace rmgs::client
