#pragma once
/// @file fuzz_support.hpp
/// @brief What every fuzz target shares. A reader may refuse any input with InputError (that is
/// a correct answer); every other outcome (another exception type, a crash, a sanitizer report,
/// a hang, a huge allocation) is a bug that libFuzzer reports.

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "medspring/core/error.hpp"
#include "medspring/core/log.hpp"

namespace medspring::fuzz {

inline std::string as_string(const std::uint8_t* data, std::size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

/// @brief Stops with a message when the reader broke a promise on input it accepted (libFuzzer
/// reports the abort with the input that caused it).
inline void check(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "fuzz invariant failed: %s\n", what);
    std::abort();
  }
}

}  // namespace medspring::fuzz
