#pragma once
// What the executables share at start-up: the DDS options every one takes (--domain,
// --transport), and an agent process's identity. Header-only so that the dds library does not
// depend on CLI11; the executables do.

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cstdint>
#include <iostream>
#include <string>

#include "dmu/agents/agent_runtime.hpp"
#include "dmu/dds/dds_bus.hpp"

namespace dmu::dds {

struct CliOptions {
  int domain = -1;  // -1: $DMU_DOMAIN, else 0
  std::string transport = "udp";

  void add_to(CLI::App& app) {
    app.add_option("--domain", domain, "DDS domain id (default: $DMU_DOMAIN or 0)")
        ->check(CLI::Range(0, 232));
    app.add_option(
           "--transport", transport,
           "DDS transport: udp (default; survives killed processes), shm, builtin (shm + udp); "
           "$DMU_DDS_PROFILE, a Fast DDS XML profiles file (deploy/dds/), replaces it")
        ->check(CLI::IsMember({"udp", "shm", "builtin"}));
  }

  // Throws std::invalid_argument for a bad $DMU_DOMAIN.
  DdsOptions options(const std::string& participant_name = "dmu") const {
    DdsOptions o;
    o.domain = domain >= 0 ? domain : default_domain();
    o.transport = parse_transport(transport);
    o.participant_name = participant_name;
    return o;
  }
};

// The options of an agent process (dmu-agent, dmu-operator): its id and kind, this host and pid.
inline AgentOptions agent_process_options(const std::string& id, const std::string& kind,
                                          bool linger, bool quiet) {
  char host[256] = {};
  gethostname(host, sizeof host - 1);
  AgentOptions o;
  o.id = id;
  o.kind = kind;
  o.host = host;
  o.pid = static_cast<std::uint32_t>(getpid());
  o.exit_when_session_stops = !linger;
  o.log = quiet ? nullptr : &std::cerr;
  return o;
}

}  // namespace dmu::dds
