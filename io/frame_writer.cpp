#include "io/frame_writer.h"

#include <chrono>

namespace ferro {

FrameWriter::FrameWriter(bool async, int depth) : async_(async), depth_(depth < 1 ? 1 : depth) {
  if (async_) thread_ = std::thread([this] { run(); });
}

FrameWriter::~FrameWriter() {
  if (!async_) return;
  {
    std::unique_lock<std::mutex> lk(m_);
    cv_.wait(lk, [this] { return jobs_.empty() && !busy_; });
    stop_ = true;
  }
  cv_.notify_all();
  thread_.join();
}

void FrameWriter::rethrow() {  // with m_ held (async) or not (sync)
  if (error_) {
    std::exception_ptr e = error_;
    error_ = nullptr;
    std::rethrow_exception(e);
  }
}

void FrameWriter::post(std::function<void()> job) {
  if (!async_) {
    job();
    return;
  }
  const auto t0 = std::chrono::steady_clock::now();
  {
    std::unique_lock<std::mutex> lk(m_);
    cv_.wait(lk, [this] { return int(jobs_.size()) < depth_ || error_; });
    waited_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    rethrow();
    jobs_.push_back(std::move(job));
  }
  cv_.notify_all();
}

void FrameWriter::flush() {
  if (!async_) return;
  const auto t0 = std::chrono::steady_clock::now();
  std::unique_lock<std::mutex> lk(m_);
  cv_.wait(lk, [this] { return (jobs_.empty() && !busy_) || error_; });
  waited_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  rethrow();
}

void FrameWriter::run() {
  for (;;) {
    std::function<void()> job;
    {
      std::unique_lock<std::mutex> lk(m_);
      cv_.wait(lk, [this] { return stop_ || !jobs_.empty(); });
      if (jobs_.empty()) return;  // stop_ and nothing left
      job = std::move(jobs_.front());
      jobs_.pop_front();
      busy_ = true;
    }
    cv_.notify_all();  // a place in the queue is free
    try {
      job();
    } catch (...) {
      std::lock_guard<std::mutex> lk(m_);
      if (!error_) error_ = std::current_exception();
      jobs_.clear();  // nothing more is written after a failure
    }
    {
      std::lock_guard<std::mutex> lk(m_);
      busy_ = false;
    }
    cv_.notify_all();
  }
}

}  // namespace ferro
