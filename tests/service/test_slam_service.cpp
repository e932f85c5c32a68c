// The gRPC Slam service over loopback, in-process: bad input is rejected with a reason and
// counted while the session goes on; auth, caps and unknown ids give their status codes.
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <string>

#include "service_fixture.hpp"

namespace {

using namespace rmgs;
using namespace rmgs_service_test;

TEST_F(ServiceFixture, MalformedPacketsAreRejectedWithAReasonAndTheStreamGoesOn) {
  start("");
  const std::string id = create();
  ASSERT_FALSE(id.empty());
  grpc::ClientContext ctx;
  v1::StreamSensorsResponse resp;
  auto w = stub_->StreamSensors(&ctx, &resp);
  v1::StreamSensorsRequest msg;
  msg.set_session_id(id);
  const std::int64_t t0 = 1'700'000'000'000'000'000;
  *msg.add_packets() = imu(t0);
  *msg.add_packets() = imu(t0 + 5'000'000);
  // A LiDAR scan whose byte count does not match count × stride.
  v1::SensorPacket bad_stride;
  bad_stride.mutable_lidar()->set_stamp_ns(t0);
  bad_stride.mutable_lidar()->set_point_count(10);
  bad_stride.mutable_lidar()->set_point_stride(24);
  bad_stride.mutable_lidar()->set_points(std::string(100, '\0'));
  *msg.add_packets() = bad_stride;
  // A NaN in an IMU sample.
  v1::SensorPacket nan = imu(t0 + 6'000'000);
  nan.mutable_imu()->mutable_samples(0)->mutable_angular_velocity()->set_x(
      std::numeric_limits<double>::quiet_NaN());
  *msg.add_packets() = nan;
  // A huge claimed point count.
  v1::SensorPacket huge;
  huge.mutable_lidar()->set_stamp_ns(t0);
  huge.mutable_lidar()->set_point_count(3'000'000'000u);
  huge.mutable_lidar()->set_point_stride(24);
  *msg.add_packets() = huge;
  // A stamp going backwards on the IMU stream.
  *msg.add_packets() = imu(t0 - 1'000'000);
  // An unknown image encoding, and compressed bytes that are not an image.
  v1::SensorPacket enc;
  enc.mutable_image()->set_stamp_ns(t0);
  enc.mutable_image()->set_encoding(static_cast<v1::ImageEncoding>(42));
  *msg.add_packets() = enc;
  v1::SensorPacket not_jpeg;
  not_jpeg.mutable_image()->set_stamp_ns(t0);
  not_jpeg.mutable_image()->set_encoding(v1::IMAGE_ENCODING_JPEG);
  not_jpeg.mutable_image()->set_width(64);
  not_jpeg.mutable_image()->set_height(48);
  not_jpeg.mutable_image()->set_data("definitely not a jpeg");
  *msg.add_packets() = not_jpeg;
  // An empty packet.
  msg.add_packets();
  // And good data after all of it.
  *msg.add_packets() = imu(t0 + 10'000'000);
  ASSERT_TRUE(w->Write(msg));
  ASSERT_TRUE(w->WritesDone());
  const grpc::Status st = w->Finish();
  ASSERT_TRUE(st.ok()) << st.error_message();
  EXPECT_EQ(resp.accepted(), 3u);
  EXPECT_EQ(resp.rejected(), 7u);
  std::map<std::string, std::uint64_t> reasons;
  for (const auto& r : resp.rejections())
    reasons[r.reason()] += r.count();
  for (const auto& [why, n] : reasons)
    EXPECT_FALSE(why.empty()) << n << " rejections without a reason";
  EXPECT_EQ(reasons["packet: no payload"], 1u);

  // The session's status counts the same rejections, by reason, and it still runs.
  grpc::ClientContext gctx;
  v1::GetSessionRequest g;
  g.set_session_id(id);
  v1::SessionStatus s;
  ASSERT_TRUE(stub_->GetSession(&gctx, g, &s).ok());
  EXPECT_EQ(s.packets_accepted(), 3u);
  EXPECT_EQ(s.packets_rejected(), 7u);
  EXPECT_NE(s.state(), v1::SESSION_STATE_FAILED);
  std::uint64_t listed = 0;
  for (const auto& r : s.rejections())
    listed += r.count();
  EXPECT_EQ(listed, 7u);
}

TEST_F(ServiceFixture, TokensCapsAndUnknownIdsGiveTheirCodes) {
  start("s3cret", /*max_sessions=*/1);
  create(grpc::StatusCode::UNAUTHENTICATED);
  create(grpc::StatusCode::UNAUTHENTICATED, "wrong");
  const std::string id = create(grpc::StatusCode::OK, "s3cret");
  EXPECT_FALSE(id.empty());
  create(grpc::StatusCode::RESOURCE_EXHAUSTED, "s3cret");  // the cap is 1

  grpc::ClientContext ctx;
  ctx.AddMetadata("authorization", "Bearer s3cret");
  v1::GetSessionRequest g;
  g.set_session_id("ses-nope");
  v1::SessionStatus s;
  EXPECT_EQ(stub_->GetSession(&ctx, g, &s).error_code(), grpc::StatusCode::NOT_FOUND);

  grpc::ClientContext bad;
  bad.AddMetadata("authorization", "Bearer s3cret");
  v1::CreateSessionRequest req;  // no sensors
  v1::CreateSessionResponse resp;
  EXPECT_EQ(stub_->CreateSession(&bad, req, &resp).error_code(),
            grpc::StatusCode::INVALID_ARGUMENT);
}

}  // namespace
