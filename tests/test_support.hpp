#pragma once
// Helpers shared by tests: temporary folders, running the CLI, the shared real data.

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

namespace medspring::test {

/// A fresh folder under the system's temporary directory, removed when the object dies.
class TempDir {
 public:
  explicit TempDir(const std::string& tag = "medspring") {
    std::random_device rd;
    path_ = std::filesystem::temp_directory_path() /
            (tag + "-" + std::to_string(rd()) + std::to_string(rd()));
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

/// Output and exit status of a command.
struct RunResult {
  int status = -1;
  std::string output;  // stdout and stderr together
};

/// Runs a shell command, its standard error with its output.
inline RunResult run_command(const std::string& command) {
  RunResult r;
  FILE* p = popen((command + " 2>&1").c_str(), "r");
  if (!p) return r;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) r.output.append(buf, n);
  const int st = pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

/// Runs the CLI under a wrapper command (`xvfb-run -a`, `env -u DISPLAY`).
inline RunResult run_cli_with_prefix(const std::string& prefix, const std::string& args) {
  return run_command(prefix + " " + std::string(MEDSPRING_CLI) + " " + args);
}

/// Runs the medspring CLI with `args` (a shell-quoted string).
inline RunResult run_cli(const std::string& args) {
  return run_cli_with_prefix("", args);
}

/// The whole content of a file (empty if it cannot be read).
inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// The shared real data folder (../shared/data beside the project).
inline std::filesystem::path shared_data() {
  return std::filesystem::path(MEDSPRING_SHARED_DATA);
}

}  // namespace medspring::test
