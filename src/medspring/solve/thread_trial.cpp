#include "medspring/solve/thread_trial.hpp"

#include <algorithm>

namespace medspring {

namespace {
double median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}
}  // namespace

ThreadTrial::ThreadTrial(int candidate)
    : m_candidate(std::max(1, candidate)), m_decided(candidate <= 1) {}

void ThreadTrial::record(double seconds) {
  if (m_decided) return;
  if (threads() != m_last) {
    m_last = threads();
    return;
  }
  const bool many = threads() > 1;
  (many ? m_many : m_one).push_back(seconds);
  const bool stalled = many && seconds > kGiveUp * median(m_one);
  if (!stalled && m_one.size() + m_many.size() < 4 * static_cast<size_t>(kBlock)) return;
  m_median_one = median(m_one);
  m_median_candidate = median(m_many);
  m_choice = !stalled && m_median_candidate < kMargin * m_median_one ? m_candidate : 1;
  m_decided = true;
}

}  // namespace medspring
