// The shared library's own source: the version it was built as (its stages come in whole).
#include "medspring/core/version.hpp"

namespace medspring {

const char* version() {
  return MEDSPRING_VERSION;
}

}  // namespace medspring
