#include "hil/engine/result.hpp"

#include <cstdio>

namespace hil::engine {

std::string CriterionResult::message() const {
  std::string m = "expected " + expected + ", actual " + actual;
  if (t) {
    char buf[48];
    std::snprintf(buf, sizeof buf, ", at t = %.3f s", *t);
    m += buf;
  }
  return m;
}

}  // namespace hil::engine
