#include "planners.hpp"

#include <ompl/base/samplers/BridgeTestValidStateSampler.h>
#include <ompl/base/samplers/GaussianValidStateSampler.h>
#include <ompl/base/samplers/ObstacleBasedValidStateSampler.h>
#include <ompl/base/samplers/UniformValidStateSampler.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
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
      // Made by plan_path itself (it needs the collision model): RetractionSampler.
      {"retract", nullptr},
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

// Two RRTConnect searches in parallel, each with its own random draws, the first path taken.
// RRTConnect was the fastest on every OMPL.app scene it solves (docs/benchmarks.md, Planning),
// and its time to a solution is heavy-tailed (Twistycool: runs of 3 s and of 17 s and more):
// the first of two independent runs cuts the tail. Of what was tried on bugtrap
// (bench/planning/findings.md) nothing solved it within 60 s, so no other planner earned the
// second core.
std::vector<std::string> default_planners() {
  return {"RRTConnect", "RRTConnect"};
}

void check_planners(const std::vector<std::string>& specs) {
  for (const auto& s : specs) planning_detail::parse_planner(s);
}

namespace planning_detail {

PlannerSpec parse_planner(const std::string& spec) {
  PlannerSpec out;
  std::vector<std::string> parts;
  for (std::size_t from = 0;;) {
    const auto colon = spec.find(':', from);
    parts.push_back(spec.substr(from, colon - from));
    if (colon == std::string::npos) break;
    from = colon + 1;
  }
  out.planner = parts[0];
  if (!planners().count(out.planner))
    throw PlanError("unknown planner '" + out.planner + "': OMPL's geometric planners here are " +
                    names_of(planners()) +
                    " (a sampler or parameters may follow, e.g. PRM:bridge, RRTConnect:range=2)");
  for (std::size_t i = 1; i < parts.size(); ++i) {
    const auto eq = parts[i].find('=');
    if (eq == std::string::npos) {
      if (!samplers().count(parts[i]) || !out.sampler.empty())
        throw PlanError("'" + parts[i] + "' in planner '" + spec +
                        "' is no valid-state sampler (one of " + names_of(samplers()) +
                        ") nor a parameter NAME=VALUE");
      out.sampler = parts[i];
    } else {
      out.params.emplace_back(parts[i].substr(0, eq), parts[i].substr(eq + 1));
    }
  }
  if (!out.params.empty()) {
    // The parameters are the planner's own: checked on one made for a throw-away space.
    auto space = std::make_shared<ob::RealVectorStateSpace>(1);
    space->setBounds(0.0, 1.0);
    const auto planner = planners().at(out.planner)(std::make_shared<ob::SpaceInformation>(space));
    for (const auto& [name, value] : out.params) {
      if (!planner->params().hasParam(name)) {
        std::vector<std::string> known;
        planner->params().getParamNames(known);
        std::string list;
        for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
        throw PlanError("planner '" + out.planner + "' has no parameter '" + name + "' (it has " +
                        list + ")");
      }
      if (!planner->params().setParam(name, value))
        throw PlanError("planner '" + out.planner + "': '" + value + "' is no value for " + name);
    }
  }
  return out;
}

ob::PlannerPtr make_planner(const PlannerSpec& spec, const ob::SpaceInformationPtr& si) {
  if (!spec.sampler.empty() && samplers().at(spec.sampler))
    si->setValidStateSamplerAllocator(samplers().at(spec.sampler));
  ob::PlannerPtr planner = planners().at(spec.planner)(si);
  for (const auto& [name, value] : spec.params) planner->params().setParam(name, value);
  return planner;
}

}  // namespace planning_detail
}  // namespace dmu
