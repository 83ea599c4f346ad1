#pragma once
/// @file progress.hpp
/// @brief Progress of long work on the terminal: a redrawn line on a terminal, sparse log lines
/// otherwise (so CI logs stay short).

#include <chrono>
#include <string>

namespace medspring {

/// @brief Reports "label: done/total detail" to standard error, at most a few times a second.
class Progress {
 public:
  /// @param label what is being done, e.g. "balloon"
  /// @param total expected number of steps (an upper bound is fine)
  /// @param enabled false silences it (tests, --quiet)
  Progress(std::string label, long total, bool enabled = true);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  /// @brief Records that `done` steps are finished; `detail` is appended (e.g. "volume 130 ml").
  void update(long done, const std::string& detail = {});
  /// @brief Ends the line with a final message.
  void finish(const std::string& detail = {});

 private:
  std::string m_label;
  long m_total;
  bool m_enabled;
  bool m_tty;
  bool m_finished = false;
  std::chrono::steady_clock::time_point m_start, m_last;
};

}  // namespace medspring
