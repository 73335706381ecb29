#include "strand_pool.hpp"

#include <algorithm>

namespace quell::dds {

StrandPool::StrandPool(int threads) {
  for (int i = 0; i < std::max(1, threads); ++i) threads_.emplace_back([this] { run(); });
}

void StrandPool::stop() {
  {
    std::unique_lock lock(mutex_);
    stopping_ = true;
    // A task running on a caller's thread (run_here) uses what the pool's owner is about to
    // destroy: wait for it as for the threads.
    here_done_.wait(lock, [this] { return here_ == 0; });
  }
  wake_.notify_all();
  for (std::thread& thread : threads_) {
    if (thread.joinable() && thread.get_id() != std::this_thread::get_id()) thread.join();
  }
}

void StrandPool::post(const std::shared_ptr<Strand>& strand, std::function<void()> task) {
  {
    const std::lock_guard lock(mutex_);
    if (stopping_) return;
    strand->tasks_.push_back(std::move(task));
    if (strand->running_) return;  // its thread looks at the tasks when it is done
    schedule(strand);
  }
  wake_.notify_one();
}

bool StrandPool::take(const std::shared_ptr<Strand>& strand) {
  const std::lock_guard lock(mutex_);
  if (stopping_ || strand->running_ || strand->held_ || !strand->tasks_.empty()) return false;
  // It may still be in idle_: a thread that pops it sees it running and skips it; give_back
  // schedules its idle work again.
  strand->running_ = true;
  ++here_;
  return true;
}

void StrandPool::give_back(const std::shared_ptr<Strand>& strand) {
  {
    const std::lock_guard lock(mutex_);
    strand->running_ = false;
    if (--here_ == 0) here_done_.notify_all();
    if (stopping_) return;
    schedule(strand);
    if (ready_.empty() && idle_.empty()) return;
  }
  wake_.notify_one();
}

void StrandPool::want_idle(const std::shared_ptr<Strand>& strand) {
  {
    const std::lock_guard lock(mutex_);
    if (stopping_ || !strand->idle_) return;
    strand->idle_wanted_ = true;
    if (strand->running_) return;
    schedule(strand);
  }
  wake_.notify_one();
}

void StrandPool::hold(const std::shared_ptr<Strand>& strand) {
  const std::lock_guard lock(mutex_);
  strand->held_ = true;
}

void StrandPool::release(const std::shared_ptr<Strand>& strand) {
  {
    const std::lock_guard lock(mutex_);
    strand->held_ = false;
    if (stopping_ || strand->running_) return;
    schedule(strand);
  }
  wake_.notify_one();
}

void StrandPool::schedule(const std::shared_ptr<Strand>& strand) {
  if (strand->held_) return;  // release() schedules it
  if (!strand->tasks_.empty()) {
    if (!strand->ready_) ready_.push_back(strand), strand->ready_ = true;
  } else if (strand->idle_wanted_ && !strand->idle_queued_) {
    idle_.push_back(strand), strand->idle_queued_ = true;
  }
}

void StrandPool::run() {
  std::unique_lock lock(mutex_);
  while (true) {
    wake_.wait(lock, [this] { return stopping_ || !ready_.empty() || !idle_.empty(); });
    if (stopping_) return;
    std::shared_ptr<Strand> strand;
    std::function<void()> task;
    if (!ready_.empty()) {  // tasks first: they are what someone waits for
      strand = std::move(ready_.front());
      ready_.pop_front();
      strand->ready_ = false;
      task = std::move(strand->tasks_.front());
      strand->tasks_.pop_front();
    } else {
      strand = std::move(idle_.front());
      idle_.pop_front();
      strand->idle_queued_ = false;
      // Has tasks (they are queued in ready_ and run first) or another thread runs it: its
      // idle work is scheduled again after that.
      if (strand->running_ || !strand->tasks_.empty()) continue;
    }
    strand->running_ = true;
    lock.unlock();
    const bool idle_step = !task;
    bool more = false;
    if (idle_step) {
      more = strand->idle_();
    } else {
      task();
      task = nullptr;  // its captures are released outside the lock
    }
    lock.lock();
    strand->running_ = false;
    if (idle_step && !more) strand->idle_wanted_ = false;
    schedule(strand);
    if (!ready_.empty() || !idle_.empty()) wake_.notify_one();
  }
}

}  // namespace quell::dds
