#pragma once
// OMPL's geometric planners by name, and the valid-state samplers a name may ask for (internal
// to the planning library).

#include <ompl/base/Planner.h>
#include <ompl/base/SpaceInformation.h>

#include <string>
#include <utility>
#include <vector>

namespace dmu::planning_detail {

namespace ob = ompl::base;

// A planner spec: NAME[:SAMPLER][:PARAM=VALUE]..., e.g. PRM:bridge, RRTConnect:range=2
// (known_planners(); the parameters are OMPL's own, Planner::params()).
struct PlannerSpec {
  std::string planner;
  std::string sampler;  // empty: OMPL's default (uniform)
  std::vector<std::pair<std::string, std::string>> params;
};

// Parses and checks a spec; PlanError naming the known planners or samplers otherwise.
PlannerSpec parse_planner(const std::string& spec);

// Sets the spec's sampler on `si` (before setup) and makes its planner.
ob::PlannerPtr make_planner(const PlannerSpec& spec, const ob::SpaceInformationPtr& si);

}  // namespace dmu::planning_detail
