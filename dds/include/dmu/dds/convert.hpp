#pragma once
// Core types <-> IDL types. from_msg() copies what arrived; validation is the blackboard's.

#include "dmu/core/messages.hpp"
#include "dmu.h"

namespace dmu::dds {

msg::SceneDescription to_msg(const SessionDescription& d);
SessionDescription from_msg(const msg::SceneDescription& m);
msg::SceneState to_msg(const StateData& s);
StateData from_msg(const msg::SceneState& m);
msg::Contribution to_msg(const Contribution& c);
Contribution from_msg(const msg::Contribution& m);
msg::AgentStatus to_msg(const AgentStatusData& s);
AgentStatusData from_msg(const msg::AgentStatus& m);
msg::Control to_msg(const ControlData& c);
ControlData from_msg(const msg::Control& m);
msg::Event to_msg(const EventData& e);
EventData from_msg(const msg::Event& m);

}  // namespace dmu::dds
