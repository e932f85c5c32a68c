#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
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
