// pitseg: the offline tool. Subcommands are in cmd_*.cpp.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <exception>

#include "pitseg/commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{
      "pitseg - lidar ground segmentation for open-pit mines (RS-LiDAR-M1 + CGI-610).\n"
      "Offline tool: inspect recordings, simulate a mine, build maps, replay, evaluate, render, bench."};
  app.require_subcommand(1);
  app.set_version_flag("--version", "pitseg 0.1.0");
  pitseg::tools::add_lidar_command(app);
  pitseg::tools::add_fallback_command(app);
  pitseg::tools::add_map_command(app);
  pitseg::tools::add_run_command(app);
  pitseg::tools::add_sim_command(app);
  pitseg::tools::add_nav_command(app);
  pitseg::tools::add_eval_command(app);
  pitseg::tools::add_view_command(app);
  pitseg::tools::add_echo_command(app);
  pitseg::tools::add_bench_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "pitseg: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
