#pragma once
// A refused command line: exit status 2, exactly one "error:" line naming the input with what
// was expected, no crash, and nothing written where the output would go.

#include <gtest/gtest.h>

#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "test_support.hpp"

namespace medspring::test {

/// Runs `medspring -q <args>` and checks the refusal; `written` is the path the command would
/// have written (a folder or a file), which must not exist afterwards.
inline void expect_cli_refusal(const std::string& args, const std::filesystem::path& written,
                               const std::vector<std::string>& fragments) {
  const RunResult r = run_cli("-q " + args);
  EXPECT_EQ(r.status, 2) << args << "\n" << r.output;
  std::istringstream lines(r.output);
  std::string line, error;
  int errors = 0;
  while (std::getline(lines, line))
    if (line.rfind("error: ", 0) == 0) {
      ++errors;
      error = line;
    }
  EXPECT_EQ(errors, 1) << args << "\n" << r.output;
  for (const std::string& f : fragments)
    EXPECT_NE(error.find(f), std::string::npos) << "missing '" << f << "' in: " << r.output;
  EXPECT_EQ(r.output.find("internal error"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(written)) << "left behind: " << written;
}

}  // namespace medspring::test
