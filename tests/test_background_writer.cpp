// The background writer of a run's frames and checkpoints (run/background_writer.h): tasks in the order
// posted, errors back to the run loop, a bounded queue, nothing posted lost at the end.
#include <atomic>
#include <catch2/catch.hpp>
#include <chrono>
#include <future>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "run/background_writer.h"

using ks::BackgroundWriter;

TEST_CASE("the background writer runs its tasks one at a time in the order posted", "[background_writer]") {
  std::vector<int> order;  // touched by the writer's thread only, read after drain()
  BackgroundWriter writer(2);
  for (int k = 0; k < 100; ++k) writer.post([&order, k] { order.push_back(k); });
  writer.drain();
  REQUIRE(order.size() == 100);
  for (int k = 0; k < 100; ++k) CHECK(order[k] == k);
}

TEST_CASE("a failed task's error reaches the run loop once, and the tasks after it do not run",
          "[background_writer]") {
  std::atomic<int> ran = 0;
  BackgroundWriter writer(4);
  // The failing task throws only once the task after it is queued: otherwise the third post() could
  // already see the failure and report it itself (the next test pins that path).
  std::promise<void> third_posted;
  std::shared_future<void> queued = third_posted.get_future().share();
  writer.post([&] { ++ran; });
  writer.post([queued] {
    queued.wait();
    throw std::runtime_error("disk full");
  });
  writer.post([&] { ++ran; });
  third_posted.set_value();
  CHECK_THROWS_WITH(writer.drain(), "disk full");
  CHECK(ran == 1);
  CHECK_NOTHROW(writer.check());  // reported already: the run's cleanup goes on quietly
  CHECK_NOTHROW(writer.post([&] { ++ran; }));
  CHECK_NOTHROW(writer.drain());
  CHECK(ran == 1);
}

TEST_CASE("a post() after a task failed reports the error once, and queues nothing", "[background_writer]") {
  std::atomic<int> ran = 0;
  BackgroundWriter writer(2);
  writer.post([] { throw std::runtime_error("disk full"); });
  // drain() would report the error itself; wait for the failure through the same lock post() takes.
  bool reported = false;
  for (int attempt = 0; attempt < 1000 && !reported; ++attempt) {
    try {
      writer.post([&] { ++ran; });  // queued behind the failing task, or refused once it failed
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    } catch (const std::runtime_error& error) {
      reported = std::string(error.what()) == "disk full";
    }
  }
  CHECK(reported);
  CHECK_NOTHROW(writer.drain());
  CHECK(ran == 0);
}

TEST_CASE("check() reports a failure without waiting for the tasks", "[background_writer]") {
  BackgroundWriter writer(2);
  std::promise<void> failed;
  writer.post([&] {
    failed.set_value();
    throw std::runtime_error("cannot write frames.h5");
  });
  failed.get_future().wait();
  // The failure is recorded just after the task returns: poll until check() sees it.
  bool reported = false;
  for (int attempt = 0; attempt < 1000 && !reported; ++attempt) {
    try {
      writer.check();
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    } catch (const std::runtime_error& error) {
      reported = std::string(error.what()) == "cannot write frames.h5";
    }
  }
  CHECK(reported);
}

TEST_CASE("post() waits while the queue is full, and the writer finishes what was posted when it goes",
          "[background_writer]") {
  std::promise<void> release;
  std::shared_future<void> released = release.get_future().share();
  std::atomic<int> ran = 0;
  std::atomic<bool> fourth_posted = false;
  {
    BackgroundWriter writer(2);
    std::promise<void> started;
    writer.post([&, released] {
      started.set_value();
      released.wait();
      ++ran;
    });
    started.get_future().wait();  // the first task holds the thread
    writer.post([&] { ++ran; });  // two wait
    writer.post([&] { ++ran; });
    std::thread poster([&] {
      writer.post([&] { ++ran; });  // a third would pass the capacity: it waits
      fourth_posted = true;
    });
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    CHECK_FALSE(fourth_posted);
    release.set_value();
    poster.join();
    CHECK(fourth_posted);
  }  // the destructor runs what is still queued
  CHECK(ran == 4);
}
