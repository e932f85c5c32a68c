#include "lib/session_watcher.hpp"

#include <grpcpp/client_context.h>

#include "lib/rpc_error.hpp"

namespace rmgs::client {

struct SessionWatcher::Call {
  grpc::ClientContext context;
};

SessionWatcher::SessionWatcher(const SlamClient& client, std::string session_id, UpdateFn on_update,
                               double max_rate_hz)
    : client_(client), on_update_(std::move(on_update)), call_(std::make_unique<Call>()) {
  client_.prepare(call_->context, std::chrono::milliseconds(0));
  v1::WatchSessionRequest request;
  request.set_session_id(std::move(session_id));
  request.set_max_rate_hz(max_rate_hz);
  thread_ = std::thread([this, request] { run(request); });
}

SessionWatcher::~SessionWatcher() {
  stop();
}

void SessionWatcher::run(const v1::WatchSessionRequest& request) {
  thread_id_.store(std::this_thread::get_id());
  auto reader = client_.stub().WatchSession(&call_->context, request);
  v1::SessionUpdate update;
  bool callback_failed = false;
  while (reader->Read(&update)) {
    if (callback_failed || stopping_.load()) continue;  // drain after a cancel
    ++updates_;
    try {
      on_update_(update);
    } catch (...) {
      error_ = std::current_exception();
      callback_failed = true;
      call_->context.TryCancel();
    }
  }
  const grpc::Status status = reader->Finish();
  if (!callback_failed && !status.ok() && !stopping_.load())
    error_ = std::make_exception_ptr(RpcError("WatchSession", status));
  finished_.store(true);
}

void SessionWatcher::stop() {
  stopping_.store(true);
  call_->context.TryCancel();
  if (std::this_thread::get_id() == thread_id_.load()) return;
  join();
}

void SessionWatcher::join() {
  std::lock_guard<std::mutex> lock(join_mutex_);
  if (thread_.joinable()) thread_.join();
}

void SessionWatcher::wait() {
  join();
  if (error_) std::rethrow_exception(error_);
}

}  // namespace rmgs::client
