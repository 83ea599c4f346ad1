#pragma once
// Picks the thread count of a solver whose results do not depend on it by timing its own steps
// (internal to the solve module): whether a second core pays depends on the machine (its
// caches, whether its cores are real, what else runs) as much as on the model, so it is
// measured where it runs rather than guessed.

#include <vector>

namespace medspring {

class ThreadTrial {
 public:
  /// Steps timed at each count, in two blocks each, one count after the other.
  static constexpr int kBlock = 4;
  /// More threads are kept only where their median step is at least this much shorter: a tie
  /// within the timer's noise keeps one thread, which leaves the other cores to the caller.
  static constexpr double kMargin = 0.95;
  /// A step on more threads that takes this many times one thread's median ends the trial on
  /// one thread at once: on a machine whose other cores are busy, a parallel loop's threads
  /// wait on each other for whole time slices, and a real-time loop cannot afford the rest of
  /// the trial.
  static constexpr double kGiveUp = 2.0;

  /// `candidate`: the most threads worth trying; 1 or less decides on one thread at once.
  explicit ThreadTrial(int candidate);
  /// The thread count the next step runs with.
  int threads() const { return m_decided ? m_choice : (block() % 2 == 0 ? 1 : m_candidate); }
  bool decided() const { return m_decided; }
  /// The last step's time (s), run with threads(). The first step on each count is left out:
  /// the first prepares, and the first after a switch wakes or starts the threads and fills
  /// their caches.
  void record(double seconds);
  /// The medians of the steps timed at one thread and at the candidate (s; 0 before decided).
  double median_one() const { return m_median_one; }
  double median_candidate() const { return m_median_candidate; }

 private:
  int block() const { return static_cast<int>(m_one.size() + m_many.size()) / kBlock; }
  int m_candidate = 1, m_choice = 1;
  bool m_decided = false;
  int m_last = 0;  // the count of the last step recorded or left out
  std::vector<double> m_one, m_many;
  double m_median_one = 0, m_median_candidate = 0;
};

}  // namespace medspring
