#pragma once
/// @file triple_buffer.hpp
/// @brief The latest of a stream of values, handed from one writing thread to readers without
/// the writer ever waiting: the writer fills its own buffer and swaps it with the middle one;
/// a reader swaps the middle one with its own when it holds something newer. Readers share
/// the reading side among themselves by a mutex the writer never takes.

#include <array>
#include <atomic>
#include <mutex>

namespace medspring {

template <class T>
class TripleBuffer {
 public:
  explicit TripleBuffer(const T& initial = T()) : m_buffers{initial, initial, initial} {}
  TripleBuffer(const TripleBuffer&) = delete;
  TripleBuffer& operator=(const TripleBuffer&) = delete;

  /// @brief The writer's buffer, to fill before publish() (the writing thread only).
  T& back() { return m_buffers[m_back]; }
  /// @brief Makes back() the latest value and hands the writer a free buffer. Never waits.
  void publish() {
    m_back = m_middle.exchange(m_back | kFresh, std::memory_order_acq_rel) & kIndex;
  }

  /// @brief Copies the latest published value into `out` (any thread; readers take turns).
  /// @return whether it is newer than what the previous read returned
  bool read(T& out) {
    std::lock_guard<std::mutex> lock(m_readers);
    const bool fresh = (m_middle.load(std::memory_order_relaxed) & kFresh) != 0;
    if (fresh) m_front = m_middle.exchange(m_front, std::memory_order_acq_rel) & kIndex;
    out = m_buffers[m_front];
    return fresh;
  }

 private:
  static constexpr int kIndex = 3, kFresh = 4;
  std::array<T, 3> m_buffers;
  int m_back = 0;                // the writer's
  int m_front = 1;               // the readers', under m_readers
  std::atomic<int> m_middle{2};  // index, plus kFresh when the writer published since the last read
  std::mutex m_readers;
};

}  // namespace medspring
