#pragma once
// Reading an agent's contribution in tests.

#include <cmath>
#include <string>
#include <string_view>

#include "dmu/blackboard/blackboard.hpp"

namespace dmu::test {

// The delta the contribution gives `dof`, 0 when it gives none.
inline double delta(const Contribution& c, const std::string& dof) {
  for (const auto& [n, v] : c.deltas)
    if (n == dof) return v;
  return 0.0;
}

// A diagnostic's value, NaN when absent.
inline double diagnostic(const Contribution& c, std::string_view name) {
  for (const auto& [n, v] : c.diagnostics)
    if (n == name) return v;
  return std::nan("");
}

}  // namespace dmu::test
