#include "lib/rpc_error.hpp"

namespace rmgs::client {

std::string status_code_name(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::OK:
      return "OK";
    case grpc::StatusCode::CANCELLED:
      return "CANCELLED";
    case grpc::StatusCode::UNKNOWN:
      return "UNKNOWN";
    case grpc::StatusCode::INVALID_ARGUMENT:
      return "INVALID_ARGUMENT";
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      return "DEADLINE_EXCEEDED";
    case grpc::StatusCode::NOT_FOUND:
      return "NOT_FOUND";
    case grpc::StatusCode::ALREADY_EXISTS:
      return "ALREADY_EXISTS";
    case grpc::StatusCode::PERMISSION_DENIED:
      return "PERMISSION_DENIED";
    case grpc::StatusCode::UNAUTHENTICATED:
      return "UNAUTHENTICATED";
    case grpc::StatusCode::RESOURCE_EXHAUSTED:
      return "RESOURCE_EXHAUSTED";
    case grpc::StatusCode::FAILED_PRECONDITION:
      return "FAILED_PRECONDITION";
    case grpc::StatusCode::ABORTED:
      return "ABORTED";
    case grpc::StatusCode::OUT_OF_RANGE:
      return "OUT_OF_RANGE";
    case grpc::StatusCode::UNIMPLEMENTED:
      return "UNIMPLEMENTED";
    case grpc::StatusCode::INTERNAL:
      return "INTERNAL";
    case grpc::StatusCode::UNAVAILABLE:
      return "UNAVAILABLE";
    case grpc::StatusCode::DATA_LOSS:
      return "DATA_LOSS";
    default:
      break;
  }
  return "UNKNOWN_CODE_" + std::to_string(static_cast<int>(code));
}

namespace {

std::string describe(const std::string& rpc, const grpc::Status& status) {
  std::string s = rpc + ": " + status_code_name(status.error_code());
  if (!status.error_message().empty()) s += ": " + status.error_message();
  return s;
}

}  // namespace

RpcError::RpcError(std::string rpc, const grpc::Status& status)
    : ClientError(describe(rpc, status)),
      rpc_(std::move(rpc)),
      code_(status.error_code()),
      message_(status.error_message()) {}

void check_status(const grpc::Status& status, const std::string& rpc) {
  if (!status.ok()) throw RpcError(rpc, status);
}

}  // namespace rmgs::client
