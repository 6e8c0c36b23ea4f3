// Frames written by a host thread while the simulation steps on (issue 18: the step no longer
// waits for zlib and the disk). Jobs run one at a time, in the order they were posted; the frame
// data is moved into the job, so the caller may step on at once. At most `depth` jobs wait: a
// post beyond that blocks until one is done (the memory of two or three frames, not a run's).
// An error in a job (DiskFull, a write failure) stops the thread's work and is rethrown by the
// next post() or flush(), so the run's loop handles it as it handled a write error before.
#pragma once
#include <condition_variable>
#include <deque>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>

namespace ferro {

class FrameWriter {
 public:
  // async = false: every job runs inside post() (the old behaviour; `ferro run --sync-output`).
  explicit FrameWriter(bool async, int depth = 3);
  ~FrameWriter();  // waits for the posted jobs (errors then are dropped: the run has ended)
  FrameWriter(const FrameWriter&) = delete;
  FrameWriter& operator=(const FrameWriter&) = delete;

  void post(std::function<void()> job);
  // Waits until every posted job is done; rethrows the first error of one, once.
  void flush();
  // Seconds the main thread spent waiting in post() and flush() (the writing it could not hide).
  double waited_s() const { return waited_s_; }

 private:
  void run();
  void rethrow();
  bool async_;
  int depth_;
  std::mutex m_;
  std::condition_variable cv_;
  std::deque<std::function<void()>> jobs_;
  bool busy_ = false, stop_ = false;
  std::exception_ptr error_;
  double waited_s_ = 0;
  std::thread thread_;
};

}  // namespace ferro
