#pragma once
// Core types <-> IDL types. from_msg() copies what arrived; validation is the blackboard's.

#include "dmu.h"
#include "dmu/protocol/messages.hpp"

namespace dmu::dds {

// The description without meshes (bodies carry their sizes); geometry_chunks() is the rest.
msg::SceneDescription to_msg(const SessionDescription& d);
// Bodies come back without meshes: assemble_geometry() fills them in. Throws
// std::invalid_argument when an actor's URDF cannot be read.
SessionDescription from_msg(const msg::SceneDescription& m);

// Every body's mesh cut into samples of at most about `max_bytes` each.
inline constexpr std::size_t kGeometryChunkBytes = 1 << 19;
std::vector<msg::GeometryChunk> geometry_chunks(const SessionDescription& d,
                                                std::size_t max_bytes = kGeometryChunkBytes);
std::size_t geometry_chunk_count(const SessionDescription& d,
                                 std::size_t max_bytes = kGeometryChunkBytes);
// Builds the meshes of `d`'s bodies from chunks of its session. Returns false, with a reason,
// if they do not add up (a missing or inconsistent range); chunks are untrusted input.
bool assemble_geometry(const msg::SceneDescription& m,
                       const std::vector<msg::GeometryChunk>& chunks, SessionDescription& d,
                       std::string& why);
msg::SceneState to_msg(const StateData& s);
// The same into an existing message, reusing its buffers.
void fill_msg(const StateData& s, msg::SceneState& m);
StateData from_msg(const msg::SceneState& m);
msg::Contribution to_msg(const Contribution& c);
Contribution from_msg(const msg::Contribution& m);
msg::AgentDisplay to_msg(const AgentDisplayData& d);
AgentDisplayData from_msg(const msg::AgentDisplay& m);
msg::AgentStatus to_msg(const AgentStatusData& s);
AgentStatusData from_msg(const msg::AgentStatus& m);
msg::Control to_msg(const ControlData& c);
ControlData from_msg(const msg::Control& m);
msg::Event to_msg(const EventData& e);
EventData from_msg(const msg::Event& m);
msg::SessionStatus to_msg(const SessionStatusData& s);
SessionStatusData from_msg(const msg::SessionStatus& m);

}  // namespace dmu::dds
