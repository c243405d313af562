// dmu-agent KIND: one elementary agent process. Subscribes to the scene, computes its
// contribution whenever the blackboard lists it as due, publishes it, and stops on SIGINT /
// SIGTERM or when the session ends.

#include <CLI/CLI.hpp>
#include <atomic>
#include <iostream>
#include <string_view>

#include "dmu/agents/agent_runtime.hpp"
#include "dmu/agents/registry.hpp"
#include "dmu/common/signals.hpp"
#include "dmu/dds/cli.hpp"
#include "dmu/dds/dds_bus.hpp"

int main(int argc, char** argv) {
  // `dmu-agent KIND --help`: the kind's parameters before the options (CLI11 answers --help
  // before it reads the positional kind).
  for (int i = 1; i < argc; ++i)
    if (const dmu::AgentKind* k = dmu::find_agent_kind(argv[i])) {
      for (int j = 1; j < argc; ++j)
        if (std::string_view(argv[j]) == "--help" || std::string_view(argv[j]) == "-h") {
          std::cout << dmu::describe_kind(*k) << "\n";
          break;
        }
      break;
    }
  std::string kinds;
  for (const auto& k : dmu::agent_kinds()) kinds += (kinds.empty() ? "" : ", ") + k;
  CLI::App app{
      "dmu-agent: one elementary agent of dmu-agents. Its parameters come from the\n"
      "scenario the blackboard publishes; the process only needs its kind and id.\n"
      "Kinds: " +
      kinds + " (dmu-agent --list-kinds; dmu-agent KIND --help for a kind's parameters)"};
  std::string kind;
  std::string id;
  dmu::dds::CliOptions dds_cli;
  bool linger = false;
  bool quiet = false;
  bool list_kinds = false;
  app.add_option("kind", kind, "agent kind")->check(CLI::IsMember(dmu::agent_kinds()));
  app.add_option("--id", id, "agent id, as in the scenario (default: the kind)");
  dds_cli.add_to(app);
  app.add_flag("--linger", linger, "stay for the next session instead of exiting when one ends");
  app.add_flag("-q,--quiet", quiet, "print errors only");
  app.add_flag("--list-kinds", list_kinds, "print every kind and its parameters, then exit");
  CLI11_PARSE(app, argc, argv);
  if (list_kinds) {
    for (const auto& k : dmu::agent_registry()) std::cout << dmu::describe_kind(k) << "\n";
    return 0;
  }
  if (kind.empty()) {
    std::cerr << "dmu-agent: give the agent's kind (one of " << kinds << ")\n";
    return 2;
  }
  if (id.empty()) id = kind;

  const std::atomic<bool>& stop = dmu::common::stop_on_signals();
  try {
    dmu::dds::DdsOptions options = dds_cli.options();
    dmu::dds::DdsAgentBus bus(options, id);
    return dmu::run_agent(bus, dmu::dds::agent_process_options(id, kind, linger, quiet), stop);
  } catch (const std::exception& e) {
    std::cerr << "dmu-agent " << id << ": " << e.what() << "\n";
    return 1;
  }
}
