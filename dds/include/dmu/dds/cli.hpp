#pragma once
// The DDS options every executable takes (--domain, --transport), in one place. Header-only so
// that the dds library does not depend on CLI11; the executables do.

#include <CLI/CLI.hpp>
#include <string>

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

}  // namespace dmu::dds
