// A minimal parallel loop on std::thread (docs/dependencies.md: 1.9x on 2 cores): items are
// claimed in order from a shared counter and each writes only its own result slot, so the
// results do not depend on the number of threads or on scheduling.
#pragma once
#include <cstddef>
#include <functional>

namespace recoil::analysis {

/// Threads to use for `requested` (<= 0: all cores, at least 1).
int thread_count(int requested);

/// Runs body(i) for i in [0, n) on `threads` threads (the caller's thread is one of them).
/// An exception thrown by body(i) stops the claiming of new items; after all threads have
/// finished, the exception of the smallest such i is rethrown (deterministic).
void parallel_for(std::size_t n, int threads, const std::function<void(std::size_t)>& body);

/// Jobs side by side whose starts are in order: start(i) runs under one lock, for i = 0, 1, ...
/// in turn (a progress line, a budget check: what it records is in job order whatever the
/// threads), and body(i) runs, unlocked, only where start(i) returned true. Exceptions as in
/// parallel_for (of start or body, the smallest i's is rethrown).
void parallel_for_ordered(std::size_t n, int threads, const std::function<bool(std::size_t)>& start,
                          const std::function<void(std::size_t)>& body);

}  // namespace recoil::analysis
