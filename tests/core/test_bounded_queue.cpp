#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <string>
#include <thread>

#include "core/bounded_queue.hpp"

using rmgs::core::BoundedQueue;

TEST(BoundedQueue, FifoOrder) {
  BoundedQueue<int> q(4);
  for (int i = 0; i < 4; ++i)
    EXPECT_TRUE(q.push(i));
  for (int i = 0; i < 4; ++i)
    EXPECT_EQ(q.pop().value(), i);
  EXPECT_FALSE(q.try_pop().has_value());
}

TEST(BoundedQueue, TryPushRefusesWhenFull) {
  BoundedQueue<int> q(1);
  int a = 1, b = 2;
  EXPECT_TRUE(q.try_push(a));
  EXPECT_FALSE(q.try_push(b));
  EXPECT_EQ(q.size(), 1u);
}

TEST(BoundedQueue, PushBlocksUntilSpace) {
  BoundedQueue<int> q(1);
  q.push(1);
  std::atomic<bool> pushed{false};
  std::thread producer([&] {
    q.push(2);
    pushed = true;
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_FALSE(pushed.load()) << "push must wait while the queue is full";
  EXPECT_EQ(q.pop().value(), 1);
  producer.join();
  EXPECT_TRUE(pushed.load());
  EXPECT_EQ(q.pop().value(), 2);
}

TEST(BoundedQueue, CloseWakesConsumersAndDrains) {
  BoundedQueue<int> q(3);
  q.push(7);
  q.close();
  EXPECT_FALSE(q.push(8));
  EXPECT_EQ(q.pop().value(), 7);  // what was queued is still delivered
  EXPECT_FALSE(q.pop().has_value());

  BoundedQueue<int> empty(2);
  std::thread consumer([&] { EXPECT_FALSE(empty.pop().has_value()); });
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  empty.close();
  consumer.join();
}

TEST(BoundedQueue, CloseWakesBlockedProducer) {
  BoundedQueue<int> q(1);
  q.push(1);
  std::thread producer([&] { EXPECT_FALSE(q.push(2)); });
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  q.close();
  producer.join();
}

TEST(BoundedQueue, ManyProducersConsumersLoseNothing) {
  BoundedQueue<int> q(8);
  constexpr int kPerProducer = 2000;
  std::atomic<long> sum{0};
  std::vector<std::thread> threads;
  for (int p = 0; p < 3; ++p)
    threads.emplace_back([&] {
      for (int i = 1; i <= kPerProducer; ++i)
        q.push(i);
    });
  std::vector<std::thread> consumers;
  for (int c = 0; c < 2; ++c)
    consumers.emplace_back([&] {
      while (auto v = q.pop())
        sum += *v;
    });
  for (auto& t : threads)
    t.join();
  q.close();
  for (auto& t : consumers)
    t.join();
  EXPECT_EQ(sum.load(), 3L * kPerProducer * (kPerProducer + 1) / 2);
}

TEST(BoundedQueue, ZeroCapacityIsAnError) {
  EXPECT_THROW(BoundedQueue<int>(0), std::invalid_argument);
}

// Issue 18: a count alone does not bound memory when a client sizes the items.
TEST(BoundedQueue, AByteBudgetBoundsWhatIsQueued) {
  using Blob = std::string;
  BoundedQueue<Blob> q(100, /*byte_capacity=*/10, [](const Blob& b) { return b.size(); });
  Blob a(6, 'a'), b(4, 'b'), c(1, 'c');
  EXPECT_TRUE(q.try_push(a));
  EXPECT_TRUE(q.try_push(b));  // exactly 10
  EXPECT_FALSE(q.try_push(c)) << "over the byte budget";
  EXPECT_EQ(q.bytes(), 10u);
  EXPECT_EQ(q.pop().value(), "aaaaaa");
  EXPECT_EQ(q.bytes(), 4u);
  EXPECT_TRUE(q.try_push(c));
  // An item larger than the whole budget still enters an empty queue, alone.
  while (q.try_pop()) {
  }
  Blob huge(50, 'h'), tiny(1, 't');
  EXPECT_TRUE(q.try_push(huge));
  EXPECT_FALSE(q.try_push(tiny));
  EXPECT_EQ(q.pop().value().size(), 50u);
  EXPECT_EQ(q.bytes(), 0u);
}

TEST(BoundedQueue, ProducersWaitOnTheByteBudgetAndAllResumeWhenItFrees) {
  BoundedQueue<std::string> q(100, 8, [](const std::string& s) { return s.size(); });
  q.push(std::string(8, 'x'));
  std::atomic<int> pushed{0};
  std::thread p1([&] { q.push("ab"), ++pushed; });
  std::thread p2([&] { q.push("cd"), ++pushed; });
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_EQ(pushed.load(), 0) << "pushes must wait while the bytes are spent";
  EXPECT_EQ(q.pop().value().size(), 8u);  // frees room for both
  p1.join();
  p2.join();
  EXPECT_EQ(pushed.load(), 2);
  EXPECT_EQ(q.bytes(), 4u);
  EXPECT_THROW(BoundedQueue<int>(1, 0, [](const int&) { return std::size_t{1}; }),
               std::invalid_argument);
}
