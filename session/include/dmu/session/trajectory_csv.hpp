#pragma once
// results/trajectory.csv, the one writer of its lines: the session writes it tick by tick,
// dmu-journal exports the same bytes from a journal, and dmu-verify's tests make folders of it.

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "dmu/model/model.hpp"

namespace dmu {

// ACTOR.DOF for every DOF of the model, in the order of a Configuration.
std::vector<std::string> trajectory_columns(const SceneModel& model);

// The header line: "tick", the DOF columns, "contributors", '\n'.
std::string trajectory_header(const std::vector<std::string>& dof_columns);

// One row: the tick, every value of `q` in the shortest text that reads back to the same
// double (identical runs write identical bytes), and the ids of the agents whose contributions
// produced it, ';'-separated (empty when none did), '\n'. Appended to `out`.
void append_trajectory_row(std::string& out, std::uint64_t tick, const Configuration& q,
                           const std::vector<std::string_view>& contributors);

}  // namespace dmu
