#include "planners.hpp"

#include <ompl/base/samplers/BridgeTestValidStateSampler.h>
#include <ompl/base/samplers/GaussianValidStateSampler.h>
#include <ompl/base/samplers/ObstacleBasedValidStateSampler.h>
#include <ompl/base/samplers/UniformValidStateSampler.h>
#include <ompl/geometric/planners/est/BiEST.h>
#include <ompl/geometric/planners/est/EST.h>
#include <ompl/geometric/planners/est/ProjEST.h>
#include <ompl/geometric/planners/fmt/BFMT.h>
#include <ompl/geometric/planners/fmt/FMT.h>
#include <ompl/geometric/planners/informedtrees/ABITstar.h>
#include <ompl/geometric/planners/informedtrees/BITstar.h>
#include <ompl/geometric/planners/kpiece/BKPIECE1.h>
#include <ompl/geometric/planners/kpiece/KPIECE1.h>
#include <ompl/geometric/planners/kpiece/LBKPIECE1.h>
#include <ompl/geometric/planners/pdst/PDST.h>
#include <ompl/geometric/planners/prm/LazyPRM.h>
#include <ompl/geometric/planners/prm/LazyPRMstar.h>
#include <ompl/geometric/planners/prm/PRM.h>
#include <ompl/geometric/planners/prm/PRMstar.h>
#include <ompl/geometric/planners/rrt/BiTRRT.h>
#include <ompl/geometric/planners/rrt/LBTRRT.h>
#include <ompl/geometric/planners/rrt/LazyRRT.h>
#include <ompl/geometric/planners/rrt/RRT.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/geometric/planners/rrt/RRTstar.h>
#include <ompl/geometric/planners/rrt/TRRT.h>
#include <ompl/geometric/planners/sbl/SBL.h>
#include <ompl/geometric/planners/stride/STRIDE.h>

#include <functional>
#include <map>

#include "dmu/planning/planner.hpp"

namespace dmu {

namespace og = ompl::geometric;
namespace ob = ompl::base;

namespace {

using Make = std::function<ob::PlannerPtr(const ob::SpaceInformationPtr&)>;

template <class P>
Make make() {
  return [](const ob::SpaceInformationPtr& si) { return std::make_shared<P>(si); };
}

const std::map<std::string, Make>& planners() {
  static const std::map<std::string, Make> m = {
      {"RRTConnect", make<og::RRTConnect>()},
      {"RRT", make<og::RRT>()},
      {"LazyRRT", make<og::LazyRRT>()},
      {"RRTstar", make<og::RRTstar>()},
      {"BiTRRT", make<og::BiTRRT>()},
      {"TRRT", make<og::TRRT>()},
      {"LBTRRT", make<og::LBTRRT>()},
      {"KPIECE1", make<og::KPIECE1>()},
      {"BKPIECE1", make<og::BKPIECE1>()},
      {"LBKPIECE1", make<og::LBKPIECE1>()},
      {"PRM", make<og::PRM>()},
      {"PRMstar", make<og::PRMstar>()},
      {"LazyPRM", make<og::LazyPRM>()},
      {"LazyPRMstar", make<og::LazyPRMstar>()},
      {"SBL", make<og::SBL>()},
      {"EST", make<og::EST>()},
      {"BiEST", make<og::BiEST>()},
      {"ProjEST", make<og::ProjEST>()},
      {"STRIDE", make<og::STRIDE>()},
      {"PDST", make<og::PDST>()},
      {"FMT", make<og::FMT>()},
      {"BFMT", make<og::BFMT>()},
      {"BITstar", make<og::BITstar>()},
      {"ABITstar", make<og::ABITstar>()},
  };
  return m;
}

using MakeSampler = std::function<ob::ValidStateSamplerPtr(const ob::SpaceInformation*)>;

template <class S>
MakeSampler sampler() {
  return [](const ob::SpaceInformation* si) { return std::make_shared<S>(si); };
}

// Valid-state samplers for narrow passages: bridge test (a valid midpoint between two invalid
// states), obstacle-based (the last valid state walking toward an invalid one), Gaussian
// (valid near invalid). Only planners that draw valid states
// (PRM's roadmap growth, for one) use them.
const std::map<std::string, MakeSampler>& samplers() {
  static const std::map<std::string, MakeSampler> m = {
      {"uniform", sampler<ob::UniformValidStateSampler>()},
      {"bridge", sampler<ob::BridgeTestValidStateSampler>()},
      {"obstacle", sampler<ob::ObstacleBasedValidStateSampler>()},
      {"gaussian", sampler<ob::GaussianValidStateSampler>()},
  };
  return m;
}

template <class M>
std::string names_of(const M& m) {
  std::string out;
  for (const auto& [name, unused] : m) out += (out.empty() ? "" : ", ") + name;
  return out;
}

}  // namespace

std::vector<std::string> known_planners() {
  std::vector<std::string> out;
  for (const auto& [name, unused] : planners()) out.push_back(name);
  return out;
}

std::vector<std::string> default_planners() {
  return {"RRTConnect"};
}

void check_planners(const std::vector<std::string>& specs) {
  for (const auto& s : specs) planning_detail::parse_planner(s);
}

namespace planning_detail {

PlannerSpec parse_planner(const std::string& spec) {
  PlannerSpec out;
  const auto colon = spec.find(':');
  out.planner = spec.substr(0, colon);
  if (colon != std::string::npos) out.sampler = spec.substr(colon + 1);
  if (!planners().count(out.planner))
    throw PlanError("unknown planner '" + out.planner + "': OMPL's geometric planners here are " +
                    names_of(planners()) + " (a sampler may follow a colon, e.g. PRM:bridge)");
  if (colon != std::string::npos && !samplers().count(out.sampler))
    throw PlanError("unknown valid-state sampler '" + out.sampler + "' in planner '" + spec +
                    "': the samplers are " + names_of(samplers()));
  return out;
}

ob::PlannerPtr make_planner(const PlannerSpec& spec, const ob::SpaceInformationPtr& si) {
  if (!spec.sampler.empty()) si->setValidStateSamplerAllocator(samplers().at(spec.sampler));
  return planners().at(spec.planner)(si);
}

}  // namespace planning_detail
}  // namespace dmu
