// Every agent kind of this build: one line each. The list is explicit rather than filled by
// static initialisers in each kind's file, which the linker drops from a static library when
// nothing references them (the contract test checks that every kind here is reachable).

#include <algorithm>

#include "dmu/agents/attraction.hpp"
#include "dmu/agents/constant.hpp"
#include "dmu/agents/guide.hpp"
#include "dmu/agents/head.hpp"
#include "dmu/agents/ik.hpp"
#include "dmu/agents/registry.hpp"
#include "dmu/agents/repulsion.hpp"
#include "dmu/agents/visibility.hpp"

namespace dmu {

AgentKind operator_kind();  // operator_kind.cpp: its algorithm lives in core/operator.hpp

const std::vector<AgentKind>& agent_registry() {
  static const std::vector<AgentKind> kinds = [] {
    std::vector<AgentKind> k = {
        attraction_kind(),  //
        constant_kind(),    //
        guide_kind(),       //
        head_kind(),        //
        ik_kind(),          //
        operator_kind(),    //
        repulsion_kind(),   //
        visibility_kind(),  //
    };
    std::sort(k.begin(), k.end(), [](const auto& a, const auto& b) { return a.name < b.name; });
    return k;
  }();
  return kinds;
}

}  // namespace dmu
