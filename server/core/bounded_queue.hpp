// A blocking FIFO with a fixed capacity, joining pipeline stages (DESIGN.md §2). A full
// queue makes the producer wait, which is how backpressure reaches the gRPC edge.
// close() wakes everyone: pushes then fail, pops drain what is left and then fail.
// Optionally also bounded in bytes: with a `bytes_of` cost, the queue is full when the next
// item would take it over `byte_capacity` (an item bigger than that still goes into an
// empty queue, so nothing waits forever). A count alone does not bound memory when the
// items' sizes come from a client (a LiDAR scan may be 2 points or 2 million).
#pragma once

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <limits>
#include <mutex>
#include <optional>
#include <stdexcept>

namespace rmgs::core {

template <class T>
class BoundedQueue {
 public:
  explicit BoundedQueue(std::size_t capacity,
                        std::size_t byte_capacity = std::numeric_limits<std::size_t>::max(),
                        std::function<std::size_t(const T&)> bytes_of = nullptr)
      : capacity_(capacity), byte_capacity_(byte_capacity), bytes_of_(std::move(bytes_of)) {
    if (capacity == 0) throw std::invalid_argument("BoundedQueue: capacity must be positive");
    if (byte_capacity == 0)
      throw std::invalid_argument("BoundedQueue: byte capacity must be positive");
  }
  BoundedQueue(const BoundedQueue&) = delete;
  BoundedQueue& operator=(const BoundedQueue&) = delete;

  // Waits while full. Returns false (and drops nothing of the queue) if closed.
  bool push(T value) {
    const std::size_t bytes = cost(value);
    std::unique_lock<std::mutex> lock(mutex_);
    not_full_.wait(lock, [&] { return closed_ || has_room(bytes); });
    if (closed_) return false;
    append(std::move(value), bytes);
    return true;
  }

  // Never waits. False when full or closed; `value` is left untouched then.
  bool try_push(T& value) {
    const std::size_t bytes = cost(value);
    std::lock_guard<std::mutex> lock(mutex_);
    if (closed_ || !has_room(bytes)) return false;
    append(std::move(value), bytes);
    return true;
  }

  // Waits while empty and open. nullopt once closed and drained.
  std::optional<T> pop() {
    std::unique_lock<std::mutex> lock(mutex_);
    not_empty_.wait(lock, [&] { return closed_ || !items_.empty(); });
    return take(lock);
  }

  // Never waits. nullopt when empty.
  std::optional<T> try_pop() {
    std::unique_lock<std::mutex> lock(mutex_);
    return take(lock);
  }

  void close() {
    std::lock_guard<std::mutex> lock(mutex_);
    closed_ = true;
    not_empty_.notify_all();
    not_full_.notify_all();
  }

  bool closed() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return closed_;
  }
  std::size_t size() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return items_.size();
  }
  std::size_t capacity() const { return capacity_; }
  // The summed cost of the queued items (0 without a cost function).
  std::size_t bytes() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return bytes_;
  }

 private:
  std::size_t cost(const T& value) const { return bytes_of_ ? bytes_of_(value) : 0; }
  bool has_room(std::size_t bytes) const {
    if (items_.size() >= capacity_) return false;
    if (items_.empty()) return true;  // even an item over the byte capacity, alone
    return bytes_ <= byte_capacity_ && bytes <= byte_capacity_ - bytes_;
  }
  void append(T value, std::size_t bytes) {
    items_.push_back(std::move(value));
    costs_.push_back(bytes);
    bytes_ += bytes;
    not_empty_.notify_one();
  }
  std::optional<T> take(std::unique_lock<std::mutex>&) {
    if (items_.empty()) return std::nullopt;
    T v = std::move(items_.front());
    items_.pop_front();
    bytes_ -= costs_.front();
    costs_.pop_front();
    // A freed byte budget may admit more than one waiting producer.
    not_full_.notify_all();
    return v;
  }

  const std::size_t capacity_;
  const std::size_t byte_capacity_;
  const std::function<std::size_t(const T&)> bytes_of_;
  std::deque<std::size_t> costs_;
  std::size_t bytes_ = 0;
  mutable std::mutex mutex_;
  std::condition_variable not_empty_;
  std::condition_variable not_full_;
  std::deque<T> items_;
  bool closed_ = false;
};

}  // namespace rmgs::core
