#include "medspring/core/progress.hpp"

#include <unistd.h>

#include <cstdio>

namespace medspring {

Progress::Progress(std::string label, long total, bool enabled)
    : m_label(std::move(label)),
      m_total(total),
      m_enabled(enabled),
      m_tty(isatty(fileno(stderr)) != 0),
      m_start(std::chrono::steady_clock::now()),
      m_last(m_start) {}

Progress::~Progress() {
  if (!m_finished) finish();
}

void Progress::update(long done, const std::string& detail) {
  if (!m_enabled) return;
  const auto now = std::chrono::steady_clock::now();
  // A terminal is redrawn up to 10 times a second; a log file gets a line every 2 s.
  const auto gap = m_tty ? std::chrono::milliseconds(100) : std::chrono::milliseconds(2000);
  if (now - m_last < gap) return;
  m_last = now;
  const double seconds = std::chrono::duration<double>(now - m_start).count();
  if (m_tty)
    std::fprintf(stderr, "\r\033[K%s: %ld/%ld %s (%.1f s)", m_label.c_str(), done, m_total,
                 detail.c_str(), seconds);
  else
    std::fprintf(stderr, "%s: %ld/%ld %s (%.1f s)\n", m_label.c_str(), done, m_total,
                 detail.c_str(), seconds);
  std::fflush(stderr);
}

void Progress::finish(const std::string& detail) {
  if (m_finished) return;
  m_finished = true;
  if (!m_enabled) return;
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - m_start).count();
  if (m_tty) std::fprintf(stderr, "\r\033[K");
  std::fprintf(stderr, "%s: done %s (%.2f s)\n", m_label.c_str(), detail.c_str(), seconds);
  std::fflush(stderr);
}

}  // namespace medspring
