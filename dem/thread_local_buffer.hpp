#pragma once
// A thread's entry buffer, moved onto the thread's own stack while it fills it. Per-thread
// buffers kept as std::vector<std::vector<T>> have their headers side by side in one cache
// line, and every push_back writes its vector's header: two threads pushing into neighbouring
// vectors bounce that line between their cores on every entry (the 2-thread candidate search of
// the list build did much more work than the 1-thread one: bench/RESULTS.md, "Figures behind
// the code's design"). Moved back, capacity
// and all, when the thread is done: no allocation.
//
//   ThreadLocalBuffer<std::uint32_t> local(per_thread[t]);   // cleared
//   local.get().push_back(...);                                // header on this stack
#include <utility>
#include <vector>

namespace thixodem::dem {

template <class T>
class ThreadLocalBuffer {
 public:
  explicit ThreadLocalBuffer(std::vector<T>& home) : home_(home), v_(std::move(home)) { v_.clear(); }
  ~ThreadLocalBuffer() { home_ = std::move(v_); }
  ThreadLocalBuffer(const ThreadLocalBuffer&) = delete;
  ThreadLocalBuffer& operator=(const ThreadLocalBuffer&) = delete;
  std::vector<T>& get() { return v_; }

 private:
  std::vector<T>& home_;
  std::vector<T> v_;
};

}  // namespace thixodem::dem
