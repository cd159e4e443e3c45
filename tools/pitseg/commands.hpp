#pragma once
// Each subcommand of the pitseg tool registers itself on the CLI11 app.

namespace CLI {
class App;
}

namespace pitseg::tools {

void add_lidar_command(CLI::App& app);
void add_fallback_command(CLI::App& app);
void add_map_command(CLI::App& app);
void add_run_command(CLI::App& app);
void add_nav_command(CLI::App& app);
void add_eval_command(CLI::App& app);
void add_view_command(CLI::App& app);
void add_echo_command(CLI::App& app);
void add_sim_command(CLI::App& app);
void add_bench_command(CLI::App& app);

}  // namespace pitseg::tools
