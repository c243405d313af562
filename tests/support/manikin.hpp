#pragma once
// The project's manikin as a scenario actor, for tests: the URDF of models/manikin with the
// root DOFs x, y (±5 m) and a continuous theta.

#include <string>

namespace dmu::test {

// YAML of one entry of `actors:`, named manikin; `start` is a flow mapping ("{}" for none).
inline std::string manikin_actor(const std::string& start = "{}") {
  return std::string("  - name: manikin\n    urdf: ") + DMU_MODELS_DIR +
         "/manikin/manikin.urdf\n"
         "    dofs:\n"
         "      - {name: x, type: translational, lower: -5, upper: 5}\n"
         "      - {name: y, type: translational, lower: -5, upper: 5}\n"
         "      - {name: theta, type: rotational, continuous: true}\n"
         "    start: " +
         start + "\n";
}

}  // namespace dmu::test
