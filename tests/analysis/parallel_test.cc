// The parallel loops: every item once, results in their own slots, the smallest failing
// item's exception rethrown; parallel_for_ordered's starts in item order under one lock.
#include "analysis/parallel.h"

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

namespace recoil::analysis {
namespace {

TEST(Parallel, OrderedStartsComeInItemOrderAndBodiesRunSideBySide) {
  for (int threads : {1, 2, 4}) {
    constexpr std::size_t n = 40;
    std::vector<std::size_t> started;  // written only under the start lock
    std::vector<int> ran(n, 0);
    std::atomic<int> running{0}, most{0};
    parallel_for_ordered(
        n, threads,
        [&](std::size_t i) {
          started.push_back(i);
          return i % 5 != 3;  // every fifth item from the fourth on is left out
        },
        [&](std::size_t i) {
          const int now = ++running;
          int seen = most.load();
          while (now > seen && !most.compare_exchange_weak(seen, now)) {
          }
          if (threads > 1 && i < 2) {
            // The first two items wait for each other (a rendezvous, not a sleep whose overlap
            // depends on the machine's load); the 60 s only keep a serial run from hanging.
            const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(60);
            while (most.load() < 2 && std::chrono::steady_clock::now() < give_up) std::this_thread::yield();
          }
          ++ran[i];
          --running;
        });
    ASSERT_EQ(started.size(), n) << threads;
    for (std::size_t i = 0; i < n; ++i) {
      EXPECT_EQ(started[i], i) << "starts in item order, " << threads << " threads";
      EXPECT_EQ(ran[i], i % 5 != 3 ? 1 : 0) << "item " << i << ", " << threads << " threads";
    }
    if (threads == 1) {
      EXPECT_EQ(most.load(), 1);
    } else {
      EXPECT_GT(most.load(), 1) << "side by side";
    }
  }
}

TEST(Parallel, OrderedRethrowsTheSmallestFailingItemsExceptionAndStartsNoMore) {
  std::atomic<int> started{0};
  try {
    parallel_for_ordered(
        100, 2,
        [&](std::size_t i) {
          ++started;
          if (i == 7) throw std::runtime_error("start 7");
          return true;
        },
        [&](std::size_t i) {
          if (i == 5) throw std::runtime_error("body 5");
        });
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), "body 5");
  }
  EXPECT_LT(started.load(), 100) << "claiming stops after a failure";
}

TEST(Parallel, ForRunsEveryItemOnceWhateverTheThreads) {
  for (int threads : {1, 2, 3}) {
    std::vector<int> hit(57, 0);
    parallel_for(hit.size(), threads, [&](std::size_t i) { hit[i] += static_cast<int>(i); });
    for (std::size_t i = 0; i < hit.size(); ++i) EXPECT_EQ(hit[i], static_cast<int>(i));
  }
}

}  // namespace
}  // namespace recoil::analysis
