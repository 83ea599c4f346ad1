#pragma once
/// @file error.hpp
/// @brief How medspring reports failures.
///
/// Bad input at a boundary (a file, a flag, a config value) throws InputError, whose what() is
/// one line for the user: the input, then what was wrong and what was expected. The command-line
/// tool prints it and exits with status 2. Broken internal invariants use MEDSPRING_ASSERT, which
/// names the file and line and aborts: they are bugs, not user errors.

#include <stdexcept>
#include <string>

namespace medspring {

/// @brief A user-facing error about one input. what() is "<input>: <problem>".
class InputError : public std::runtime_error {
 public:
  /// @param input the file, flag or field at fault (as the user wrote it)
  /// @param problem what is wrong and what was expected
  InputError(const std::string& input, const std::string& problem);
  /// @brief The input named in the message.
  const std::string& input() const { return m_input; }

 private:
  std::string m_input;
};

/// @brief Aborts with the failed condition, file and line. For internal invariants only.
[[noreturn]] void assert_fail(const char* condition, const char* file, int line,
                              const std::string& message);

}  // namespace medspring

#define MEDSPRING_ASSERT(cond, msg)                                          \
  do {                                                                       \
    if (!(cond)) ::medspring::assert_fail(#cond, __FILE__, __LINE__, (msg)); \
  } while (0)
