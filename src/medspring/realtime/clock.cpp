#include "medspring/realtime/clock.hpp"

#include <thread>

namespace medspring {

void WallClock::sleep_until(double time_s) {
  const auto deadline = m_start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                      std::chrono::duration<double>(time_s));
  const auto wake = deadline - std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                   std::chrono::duration<double>(m_spin_s));
  if (std::chrono::steady_clock::now() < wake) std::this_thread::sleep_until(wake);
  while (std::chrono::steady_clock::now() < deadline) {
  }
}

}  // namespace medspring
