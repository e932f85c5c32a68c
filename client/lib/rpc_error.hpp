// Errors of the client library. Every failed RPC surfaces as an RpcError that carries the
// gRPC status code and the server's message; nothing fails silently.
#pragma once

#include <grpcpp/support/status.h>

#include <stdexcept>
#include <string>

namespace rmgs::client {

// The canonical upper-case name of a status code: "OK", "INVALID_ARGUMENT",
// "UNAUTHENTICATED", ...; "UNKNOWN_CODE_<n>" for a value outside the enum.
std::string status_code_name(grpc::StatusCode code);

// Base of everything the client library throws about the server or the connection.
class ClientError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// An RPC that ended with a non-OK status. what() is "<rpc>: <CODE>: <message>", e.g.
// "CreateSession: UNAUTHENTICATED: missing bearer token".
class RpcError : public ClientError {
 public:
  RpcError(std::string rpc, const grpc::Status& status);
  grpc::StatusCode code() const { return code_; }
  std::string code_name() const { return status_code_name(code_); }
  const std::string& rpc() const { return rpc_; }
  const std::string& message() const { return message_; }  // the server's error message

 private:
  std::string rpc_;
  grpc::StatusCode code_;
  std::string message_;
};

// The server answered with status OK but broke the wire contract (a gap in ExportMap's
// chunk offsets, a stream that ended early, ...). what() starts with the RPC name.
class ProtocolError : public ClientError {
 public:
  using ClientError::ClientError;
};

// Throws RpcError(rpc, status) unless status is OK.
void check_status(const grpc::Status& status, const std::string& rpc);

}  // namespace rmgs::client
