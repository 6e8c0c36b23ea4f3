// The writer thread of `ferro run` (io/frame_writer.h): jobs in their order, at most `depth`
// waiting, an error rethrown by the next post or flush and nothing written after it.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <thread>
#include <vector>

#include "io/frame_writer.h"

namespace ferro {

TEST(FrameWriter, RunsJobsInOrderAndFlushWaitsForThem) {
  for (bool async : {false, true}) {
    std::vector<int> done;
    {
      FrameWriter w(async, 2);
      for (int k = 0; k < 50; ++k)
        w.post([&done, k] {
          std::this_thread::sleep_for(std::chrono::microseconds(200));
          done.push_back(k);
        });
      w.flush();
      ASSERT_EQ(done.size(), 50u) << "async " << async;
      for (int k = 0; k < 50; ++k) EXPECT_EQ(done[k], k);
      w.post([&done] { done.push_back(50); });
    }  // the destructor waits for the last job
    EXPECT_EQ(done.size(), 51u);
  }
}

TEST(FrameWriter, AtMostDepthJobsWaitAndTheStepRunsOnMeanwhile) {
  FrameWriter w(true, 2);
  std::atomic<bool> open{false};
  std::atomic<int> ran{0};
  const auto gate = [&] {
    while (!open) std::this_thread::sleep_for(std::chrono::microseconds(100));
    ++ran;
  };
  // One job running (held at the gate) and two waiting: posting them does not block.
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 0; k < 3; ++k) w.post(gate);
  const double posted =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_LT(posted, 0.5);
  // A fourth must wait for a free place: released after 0.2 s, it returns no sooner.
  std::thread opener([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    open = true;
  });
  const auto t1 = std::chrono::steady_clock::now();
  w.post(gate);
  const double blocked =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
  opener.join();
  EXPECT_GT(blocked, 0.15);
  w.flush();
  EXPECT_EQ(ran.load(), 4);
  EXPECT_GT(w.waited_s(), 0.15);
}

TEST(FrameWriter, AnErrorIsRethrownOnceAndStopsTheWriting) {
  for (bool async : {false, true}) {
    FrameWriter w(async, 3);
    std::vector<int> done;
    bool thrown = false;
    try {
      w.post([&done] { done.push_back(1); });
      w.post([] { throw std::runtime_error("disk full: test"); });
      w.post([&done] { done.push_back(3); });  // async: may be queued, then dropped
      w.flush();
    } catch (const std::runtime_error& e) {
      thrown = true;
      EXPECT_STREQ(e.what(), "disk full: test");
    }
    EXPECT_TRUE(thrown) << "async " << async;
    ASSERT_GE(done.size(), 1u);
    EXPECT_EQ(done[0], 1);
    EXPECT_EQ(done.size(), 1u) << "nothing is written after the failed frame";
    EXPECT_NO_THROW(w.flush());  // once
  }
}

}  // namespace ferro
