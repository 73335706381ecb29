// A few threads running the tasks of many strands (one per stream): a strand's tasks run in
// order and one at a time, but on whichever thread is free, so a stream's segment never waits
// behind another stream's work while a thread is idle. A strand may also have idle work (its
// stream's work ahead, in small steps) that runs only while no strand has a task waiting.
// A task may also run on the caller's thread when its strand is free (run_here): one thread
// hand-off less for a stream's segment that arrives while nothing of its stream runs.
// stop() (or the destructor) runs nothing more and joins, also waiting for a run_here task in
// progress (so it must not be called from one); posting after stop() is ignored.
#pragma once

#include <condition_variable>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

namespace quell::dds {

class StrandPool {
 public:
  class Strand {
   public:
    /// One step of idle work; returns whether there is more.
    explicit Strand(std::function<bool()> idle) : idle_(std::move(idle)) {}

   private:
    friend class StrandPool;
    std::function<bool()> idle_;
    std::deque<std::function<void()>> tasks_;
    bool running_ = false;      // a thread runs its task or idle step
    bool ready_ = false;        // in ready_ (has tasks, not running)
    bool idle_wanted_ = false;  // idle work asked for and not yet done
    bool idle_queued_ = false;  // in idle_
    bool held_ = false;         // hold()
  };

  explicit StrandPool(int threads);
  ~StrandPool() { stop(); }
  StrandPool(const StrandPool&) = delete;
  StrandPool& operator=(const StrandPool&) = delete;

  /// A new strand; `idle` (may be empty) is its idle work.
  static std::shared_ptr<Strand> strand(std::function<bool()> idle = {}) {
    return std::make_shared<Strand>(std::move(idle));
  }
  void post(const std::shared_ptr<Strand>& strand, std::function<void()> task);
  /// Runs `task` now on this thread if the strand is free (none of its tasks or idle work
  /// runs, is queued or held, and the pool is not stopped): true. Otherwise false, and the
  /// caller posts it. Its later tasks and idle work wait for it as for a posted task.
  template <typename F>
  bool run_here(const std::shared_ptr<Strand>& strand, F&& task) {
    if (!take(strand)) return false;
    struct Give {  // also when the task throws
      StrandPool& pool;
      const std::shared_ptr<Strand>& strand;
      ~Give() { pool.give_back(strand); }
    } give{*this, strand};
    task();
    return true;
  }
  /// The strand's idle work is to run, step by step, until a step returns false.
  void want_idle(const std::shared_ptr<Strand>& strand);
  /// From a task of `strand`: none of its later tasks nor its idle work runs until
  /// release(strand) (e.g. while that task's reply waits on another thread).
  void hold(const std::shared_ptr<Strand>& strand);
  void release(const std::shared_ptr<Strand>& strand);
  void stop();

 private:
  void run();
  bool take(const std::shared_ptr<Strand>& strand);       // for run_here
  void give_back(const std::shared_ptr<Strand>& strand);  // after run_here's task
  void schedule(const std::shared_ptr<Strand>& strand);   // mutex_ held, strand not running

  std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<std::shared_ptr<Strand>> ready_;  // strands with tasks, oldest first
  std::deque<std::shared_ptr<Strand>> idle_;   // strands wanting idle work, round robin
  bool stopping_ = false;
  int here_ = 0;  // tasks running on callers' threads (run_here)
  std::condition_variable here_done_;
  std::vector<std::thread> threads_;  ///< last: start after the members they use
};

}  // namespace quell::dds
