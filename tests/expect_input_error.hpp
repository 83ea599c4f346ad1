#pragma once
// A check shared by tests of readers and parsers: the call must fail with an InputError whose
// message names what is wrong.

#include <gtest/gtest.h>

#include <functional>
#include <string>
#include <vector>

#include "medspring/core/error.hpp"

namespace medspring::test {

/// Runs `f`, which must throw InputError whose message holds every one of `parts`.
inline void expect_input_error(const std::function<void()>& f,
                               const std::vector<std::string>& parts) {
  try {
    f();
    ADD_FAILURE() << "no InputError; expected one mentioning " << parts.front();
  } catch (const InputError& e) {
    const std::string msg = e.what();
    for (const std::string& p : parts)
      EXPECT_NE(msg.find(p), std::string::npos) << "\"" << p << "\" not in: " << msg;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "threw a non-InputError: " << e.what();
  }
}

}  // namespace medspring::test
