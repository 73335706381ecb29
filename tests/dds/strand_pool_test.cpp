// The stream threads' scheduler: a stream's work in order and one task at a time, any free
// thread for any stream, idle work (a stream's work ahead) only when no task waits.
#include "strand_pool.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <future>
#include <memory>
#include <string>
#include <thread>
#include <vector>

namespace quell::dds {
namespace {

using namespace std::chrono_literals;

TEST(StrandPool, AStrandsTasksRunInOrderOneAtATime) {
  StrandPool pool(4);
  const auto strand = StrandPool::strand();
  std::vector<int> order;
  std::atomic<int> running{0}, overlaps{0};
  std::promise<void> done;
  for (int i = 0; i < 2000; ++i) {
    pool.post(strand, [&, i] {
      if (running.fetch_add(1) != 0) ++overlaps;
      order.push_back(i);  // no lock: the strand's tasks never overlap
      running.fetch_sub(1);
      if (i == 1999) done.set_value();
    });
  }
  ASSERT_EQ(done.get_future().wait_for(10s), std::future_status::ready);
  EXPECT_EQ(overlaps.load(), 0);
  ASSERT_EQ(order.size(), 2000u);
  for (int i = 0; i < 2000; ++i) ASSERT_EQ(order[static_cast<std::size_t>(i)], i);
}

TEST(StrandPool, AStrandDoesNotWaitBehindAnotherStrandsLongTask) {
  // Streams are not tied to a thread: while one stream's task blocks a thread, the other
  // stream's task runs on the other thread.
  StrandPool pool(2);
  const auto slow = StrandPool::strand(), quick = StrandPool::strand();
  std::promise<void> release, quick_ran;
  std::shared_future<void> released = release.get_future().share();
  pool.post(slow, [released] { released.wait(); });
  pool.post(slow, [] {});  // queued behind the blocked task, on its strand
  pool.post(quick, [&] { quick_ran.set_value(); });
  EXPECT_EQ(quick_ran.get_future().wait_for(5s), std::future_status::ready);
  release.set_value();
}

TEST(StrandPool, IdleWorkRunsOnlyWhenNoTaskWaitsAndStopsWhenDone) {
  StrandPool pool(1);
  std::vector<std::string> log;  // one thread: no lock needed between tasks
  int steps = 0;
  std::promise<void> release, finished, idle_done;
  const auto worker = StrandPool::strand([&] {
    log.push_back("idle " + std::to_string(++steps));
    if (steps == 3) idle_done.set_value();
    return steps < 3;  // three steps of work
  });
  const auto blocker = StrandPool::strand(), other = StrandPool::strand();
  std::shared_future<void> released = release.get_future().share();
  pool.post(blocker, [&, released] {
    released.wait();
    log.push_back("blocker");
  });
  pool.want_idle(worker);                            // asked for while the only thread is busy ...
  pool.post(other, [&] { log.push_back("task"); });  // ... and a task comes after it
  release.set_value();
  // A task on the worker strand once its idle work is done: no further idle step.
  ASSERT_EQ(idle_done.get_future().wait_for(5s), std::future_status::ready);
  pool.post(worker, [&] {
    log.push_back("worker task");
    finished.set_value();
  });
  ASSERT_EQ(finished.get_future().wait_for(5s), std::future_status::ready);
  pool.stop();
  EXPECT_EQ(log, (std::vector<std::string>{"blocker", "task", "idle 1", "idle 2", "idle 3",
                                           "worker task"}));
}

TEST(StrandPool, IdleWorkOfSeveralStrandsTakesTurns) {
  StrandPool pool(1);
  std::vector<std::string> log;
  std::vector<std::shared_ptr<StrandPool::Strand>> strands;
  std::vector<int> steps(3, 0);
  std::promise<void> release, finished, idle_done;
  for (int s = 0; s < 3; ++s) {
    strands.push_back(StrandPool::strand([&, s] {
      log.push_back(std::to_string(s));
      if (log.size() == 6) idle_done.set_value();
      return ++steps[static_cast<std::size_t>(s)] < 2;
    }));
  }
  const auto blocker = StrandPool::strand();
  std::shared_future<void> released = release.get_future().share();
  pool.post(blocker, [released] { released.wait(); });
  for (const auto& s : strands) pool.want_idle(s);
  release.set_value();
  ASSERT_EQ(idle_done.get_future().wait_for(5s), std::future_status::ready);
  pool.post(blocker, [&] { finished.set_value(); });
  ASSERT_EQ(finished.get_future().wait_for(5s), std::future_status::ready);
  pool.stop();
  // Round robin: no strand's idle work runs twice while another's waits.
  EXPECT_EQ(log, (std::vector<std::string>{"0", "1", "2", "0", "1", "2"}));
}

TEST(StrandPool, AHeldStrandRunsNothingUntilReleased) {
  // A stream whose first reply waits on another thread: its next segment waits too, while
  // other streams' tasks run on the freed threads.
  StrandPool pool(1);
  const auto held = StrandPool::strand(), other = StrandPool::strand();
  std::atomic<bool> later_ran{false};
  std::promise<void> held_done, other_ran, later_done;
  pool.post(held, [&] {
    pool.hold(held);
    held_done.set_value();
  });
  ASSERT_EQ(held_done.get_future().wait_for(5s), std::future_status::ready);
  pool.post(held, [&] {
    later_ran = true;
    later_done.set_value();
  });
  pool.post(other, [&] { other_ran.set_value(); });
  ASSERT_EQ(other_ran.get_future().wait_for(5s), std::future_status::ready);
  EXPECT_FALSE(later_ran.load());  // the one thread ran `other` first although `held` came first
  pool.release(held);
  EXPECT_EQ(later_done.get_future().wait_for(5s), std::future_status::ready);
}

TEST(StrandPool, RunHereRunsOnTheCallerOnlyWhenTheStrandIsFree) {
  // A steady segment is answered on the DDS listener thread when nothing of its stream runs;
  // otherwise it is queued behind its stream's work, in order.
  StrandPool pool(1);
  const auto strand = StrandPool::strand();
  std::thread::id ran_on;
  EXPECT_TRUE(pool.run_here(strand, [&] { ran_on = std::this_thread::get_id(); }));
  EXPECT_EQ(ran_on, std::this_thread::get_id());

  std::promise<void> release, started;
  std::shared_future<void> released = release.get_future().share();
  pool.post(strand, [&, released] {
    started.set_value();
    released.wait();
  });
  ASSERT_EQ(started.get_future().wait_for(5s), std::future_status::ready);
  bool ran = false;
  EXPECT_FALSE(pool.run_here(strand, [&] { ran = true; }));  // its task runs on the pool
  EXPECT_FALSE(ran);
  release.set_value();

  std::promise<void> held;
  pool.post(strand, [&] {
    pool.hold(strand);
    held.set_value();
  });
  ASSERT_EQ(held.get_future().wait_for(5s), std::future_status::ready);
  EXPECT_FALSE(pool.run_here(strand, [&] { ran = true; }));  // held: its first reply waits
  EXPECT_FALSE(ran);
  pool.release(strand);
}

TEST(StrandPool, TasksAndIdleWorkAskedForDuringRunHereRunAfterIt) {
  StrandPool pool(2);
  std::vector<std::string> log;  // the strand's work never overlaps
  std::atomic<int> running{0}, overlaps{0};
  std::promise<void> idle_done, task_done;
  int steps = 0;
  const auto strand = StrandPool::strand([&] {
    if (running.fetch_add(1) != 0) ++overlaps;
    log.push_back("idle");
    running.fetch_sub(1);
    if (++steps == 1) idle_done.set_value();
    return false;
  });
  EXPECT_TRUE(pool.run_here(strand, [&] {
    running.fetch_add(1);
    pool.want_idle(strand);
    pool.post(strand, [&] {
      if (running.fetch_add(1) != 0) ++overlaps;
      log.push_back("posted");
      running.fetch_sub(1);
      task_done.set_value();
    });
    std::this_thread::sleep_for(50ms);  // a free thread would run them now if it could
    log.push_back("here");
    running.fetch_sub(1);
  }));
  ASSERT_EQ(task_done.get_future().wait_for(5s), std::future_status::ready);
  ASSERT_EQ(idle_done.get_future().wait_for(5s), std::future_status::ready);
  pool.stop();
  EXPECT_EQ(overlaps.load(), 0);
  EXPECT_EQ(log, (std::vector<std::string>{"here", "posted", "idle"}));
}

TEST(StrandPool, StopWaitsForARunHereTaskInProgress) {
  // The router (owner of the pool) is destroyed after stop(): a segment being answered on the
  // DDS listener thread at that moment must be done by then.
  auto pool = std::make_unique<StrandPool>(1);
  const auto strand = StrandPool::strand();
  std::promise<void> entered;
  std::atomic<bool> finished{false};
  std::thread listener([&] {
    pool->run_here(strand, [&] {
      entered.set_value();
      std::this_thread::sleep_for(100ms);
      finished = true;
    });
  });
  ASSERT_EQ(entered.get_future().wait_for(5s), std::future_status::ready);
  pool->stop();
  EXPECT_TRUE(finished.load());
  listener.join();
  EXPECT_FALSE(pool->run_here(strand, [] {}));  // stopped: nothing runs any more
}

}  // namespace
}  // namespace quell::dds
