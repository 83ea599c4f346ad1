#include "medspring/core/error.hpp"

#include <cstdio>
#include <cstdlib>

namespace medspring {

InputError::InputError(const std::string& input, const std::string& problem)
    : std::runtime_error(input + ": " + problem), m_input(input) {}

void assert_fail(const char* condition, const char* file, int line, const std::string& message) {
  std::fprintf(stderr, "medspring internal error: %s:%d: assertion '%s' failed: %s\n", file, line,
               condition, message.c_str());
  std::abort();
}

}  // namespace medspring
