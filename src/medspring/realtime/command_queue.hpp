#pragma once
/// @file command_queue.hpp
/// @brief A bounded queue that any number of threads push to and one thread (the real-time
/// loop) pops from, without locks: a push never makes the popping thread wait, and a full
/// queue refuses the push instead of blocking (Vyukov's bounded queue: each cell carries a
/// sequence number that says whose turn it is).

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <utility>

namespace medspring {

template <class T>
class CommandQueue {
 public:
  /// @param capacity cells; rounded up to a power of two (at least 2)
  explicit CommandQueue(size_t capacity = 1024) {
    size_t n = 2;
    while (n < capacity) n *= 2;
    m_mask = n - 1;
    m_cells = std::make_unique<Cell[]>(n);
    for (size_t i = 0; i < n; ++i) m_cells[i].sequence.store(i, std::memory_order_relaxed);
  }
  CommandQueue(const CommandQueue&) = delete;
  CommandQueue& operator=(const CommandQueue&) = delete;

  /// @brief Adds `item` (any thread). @return false when the queue is full (nothing changes)
  bool push(T item) {
    size_t pos = m_enqueue.load(std::memory_order_relaxed);
    Cell* cell = nullptr;
    for (;;) {
      cell = &m_cells[pos & m_mask];
      const size_t seq = cell->sequence.load(std::memory_order_acquire);
      const auto diff = static_cast<std::intptr_t>(seq) - static_cast<std::intptr_t>(pos);
      if (diff == 0) {
        if (m_enqueue.compare_exchange_weak(pos, pos + 1, std::memory_order_relaxed)) break;
      } else if (diff < 0) {
        return false;  // the cell still holds an item from a lap ago: full
      } else {
        pos = m_enqueue.load(std::memory_order_relaxed);
      }
    }
    cell->item = std::move(item);
    cell->sequence.store(pos + 1, std::memory_order_release);
    return true;
  }

  /// @brief Takes the oldest item into `out` (the one consuming thread). @return false when empty
  bool pop(T& out) {
    const size_t pos = m_dequeue.load(std::memory_order_relaxed);
    Cell& cell = m_cells[pos & m_mask];
    const size_t seq = cell.sequence.load(std::memory_order_acquire);
    if (static_cast<std::intptr_t>(seq) - static_cast<std::intptr_t>(pos + 1) < 0) return false;
    out = std::move(cell.item);
    cell.item = T();
    m_dequeue.store(pos + 1, std::memory_order_relaxed);
    cell.sequence.store(pos + m_mask + 1, std::memory_order_release);
    return true;
  }

 private:
  struct Cell {
    std::atomic<size_t> sequence{0};
    T item{};
  };
  std::unique_ptr<Cell[]> m_cells;
  size_t m_mask = 0;
  alignas(64) std::atomic<size_t> m_enqueue{0};
  alignas(64) std::atomic<size_t> m_dequeue{0};
};

}  // namespace medspring
