#pragma once
// OMPL's geometric planners by name, and the valid-state samplers a name may ask for (internal
// to the planning library).

#include <ompl/base/Planner.h>
#include <ompl/base/SpaceInformation.h>

#include <string>

namespace dmu::planning_detail {

namespace ob = ompl::base;

// A planner spec: NAME or NAME:SAMPLER (planner_names() and sampler_names() list them).
struct PlannerSpec {
  std::string planner;
  std::string sampler;  // empty: OMPL's default (uniform)
};

// Parses and checks a spec; PlanError naming the known planners or samplers otherwise.
PlannerSpec parse_planner(const std::string& spec);

// Sets the spec's sampler on `si` (before setup) and makes its planner.
ob::PlannerPtr make_planner(const PlannerSpec& spec, const ob::SpaceInformationPtr& si);

}  // namespace dmu::planning_detail
