#pragma once
// What dmu-blackboard prints when a session ends.

#include <filesystem>
#include <ostream>
#include <string>

#include "dmu/scenario/scenario.hpp"
#include "dmu/session/session.hpp"

namespace dmu {

// Writes a human-readable summary of a finished session: its end, the task's verdict (with the
// comfort figures of a manikin's view), collisions, the path, the agents and the refusals.
void print_summary(std::ostream& os, const Scenario& scenario, const SessionResult& result,
                   const std::string& session_id, const std::filesystem::path& results_dir);

}  // namespace dmu
