// dmu-viewer: the virtual site and the master agent window in a browser. A DDS participant of
// the session (it reads what the blackboard publishes and the agents' displays, and sends the
// control commands dmu-ctl sends) and a web server for any number of browsers.

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <filesystem>
#include <iostream>

#include "dmu/common/signals.hpp"
#include "dmu/dds/cli.hpp"
#include "dmu/dds/dds_bus.hpp"
#include "dmu/viewer/viewer_service.hpp"

namespace {

// The page bundled at build time, beside the executable (build tree) or installed.
std::filesystem::path default_web_root(const char* argv0) {
  std::error_code ec;
  const auto exe = std::filesystem::canonical("/proc/self/exe", ec);
  const auto dir = ec ? std::filesystem::path(argv0).parent_path() : exe.parent_path();
  for (const auto& candidate : {dir / "web", dir / ".." / "share" / "dmu-agents" / "web"})
    if (std::filesystem::exists(candidate / "index.html")) return candidate;
  return dir / "web";
}
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "dmu-viewer: watch a dmu-agents session in a browser and steer it (the master agent\n"
      "window: agents' rates, Pause/Work, Δpos/Δor, intermediate targets, start/stop/reset).\n"
      "Any number of viewers, on any host of the session, may watch it; open the address it\n"
      "prints."};
  dmu::dds::CliOptions dds_cli;
  int port = 8080;
  std::string bind = "127.0.0.1";
  std::string web;
  bool quiet = false;
  app.add_option("--port", port, "HTTP port (0: any free port; the address is printed)")
      ->check(CLI::Range(0, 65535));
  app.add_option("--bind", bind,
                 "address to listen on (default 127.0.0.1: this host only; 0.0.0.0: every "
                 "interface, for browsers on other machines)");
  app.add_option("--web", web, "folder of the page (default: the one built with dmu-viewer)");
  dds_cli.add_to(app);
  app.add_flag("-q,--quiet", quiet, "print only the address and errors");
  CLI11_PARSE(app, argc, argv);

  const std::filesystem::path root =
      web.empty() ? default_web_root(argv[0]) : std::filesystem::path(web);
  if (!std::filesystem::exists(root / "index.html")) {
    std::cerr << "dmu-viewer: no page in " << root
              << " (index.html missing): build the viewer (deploy/build.sh builds the page "
                 "with npm and esbuild) or give --web\n";
    return 1;
  }
  const std::atomic<bool>& stop = dmu::common::stop_on_signals();
  dmu::common::ignore_broken_pipes();  // a browser that goes away mid-write is an error code
  try {
    const dmu::dds::DdsOptions options = dds_cli.options("dmu-viewer");
    dmu::dds::DdsViewerBus bus(options);
    dmu::viewer::ServiceOptions service;
    char host[256] = {};
    gethostname(host, sizeof host - 1);
    service.issuer = "dmu-viewer@" + std::string(host) + ":" + std::to_string(getpid());
    service.blackboard_hint = "on DDS domain " + std::to_string(options.domain);
    dmu::viewer::ViewerService viewer(bus, bind, static_cast<unsigned short>(port), root, service);
    const std::string shown = bind == "0.0.0.0" ? std::string(host) : bind;
    std::cout << "dmu-viewer: open http://" << shown << ":" << viewer.port() << "/ (DDS domain "
              << options.domain << ")" << std::endl;
    if (!quiet) std::cerr << "dmu-viewer: serving " << root.string() << std::endl;
    viewer.run(stop);
    if (!quiet) std::cerr << "dmu-viewer: stopped" << std::endl;
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "dmu-viewer: " << e.what() << "\n";
    return 1;
  }
}
