// The operator's registry entry: its schema, so that the parser checks its params like any
// other kind's. Its algorithm needs an input device and runs in dmu-operator
// (operator_bridge/), built from operator_params() (core/operator.hpp).

#include "dmu/agents/operator.hpp"
#include "dmu/agents/registry.hpp"

namespace dmu {

AgentKind operator_kind() {
  const OperatorMapping mapping;
  return {
      .name = "operator",
      .summary =
          "a person's hand on a SpaceMouse, the keyboard or a recording, with buttons that "
          "place intermediate targets",
      .dofs = DofUse::Any,
      .params =
          {
              {.name = "map",
               .type = ParamType::Text,
               .default_text = "the natural device axis of each DOF",
               .help = "device axes onto DOFs, e.g. \"tx:x,ty:y,rz:theta\""},
              {.name = "dead_zone",
               .type = ParamType::Number,
               .min = 0.0,
               .default_value = mapping.dead_zone,
               .help = "device units: smaller deflections count as none"},
              {.name = "sensitivity",
               .type = ParamType::Number,
               .min = 0.0,
               .min_open = true,
               .default_value = mapping.sensitivity,
               .help = "scales the device's values before the dead zone"},
              {.name = "crosstalk",
               .type = ParamType::Number,
               .min = 0.0,
               .max = 1.0,
               .max_open = true,
               .default_value = mapping.crosstalk,
               .help = "the weaker of translation and rotation below this share is dropped"},
              {.name = "place_button",
               .type = ParamType::Integer,
               .max = 63.0,
               .expects = "a button number 0..63 (-1: none)",
               .default_value = static_cast<double>(*mapping.place_button),
               .help = "the button that places an intermediate target where the actor is (-1: "
                       "none)"},
              {.name = "next_button",
               .type = ParamType::Integer,
               .max = 63.0,
               .expects = "a button number 0..63 (-1: none)",
               .default_value = static_cast<double>(*mapping.next_button),
               .help = "the button that places the next target of `targets` (-1: none)"},
              {.name = "targets",
               .type = ParamType::Names,
               .help = "the targets next_button places, in order"},
              {.name = "tolerance",
               .type = ParamType::Number,
               .unit = "m",
               .min = 0.0,
               .min_open = true,
               .default_text = "the goal's tolerance, else 0.05",
               .help = "a placed target counts as reached within this distance"},
              {.name = "orientation_tolerance",
               .type = ParamType::Number,
               .unit = "deg",
               .min = 0.0,
               .max = 180.0,
               .min_open = true,
               .default_text = "the goal's orientation_tolerance, else 5",
               .help = "a placed orientation counts as reached within this angle"},
              {.name = "place_orientation",
               .type = ParamType::Flag,
               .default_text = "false",
               .help = "placed targets carry the actor's orientation too"},
          },
      .runs_in = "dmu-operator",
      .check = [](const SessionDescription& d,
                  std::size_t agent) { (void)operator_params(d, agent); },
  };
}

}  // namespace dmu
