// pitseg sim: scenario in, survey + live recordings out (docs/simulator.md).
#include <CLI/CLI.hpp>

#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "common/progress.hpp"
#include "pitseg/commands.hpp"
#include "pitseg/config/rig_yaml.hpp"
#include "pitseg/sim/birdseye.hpp"
#include "pitseg/sim/simulator.hpp"

namespace pitseg::tools {
namespace {

struct SimCliOptions {
  std::string scenario;
  std::string rig = "config/rig.yaml";
  std::string out;
  std::uint64_t seed = 0;
  bool seed_given = false;
  double duration = 0.0;
  bool survey_only = false;
  bool live_only = false;
  int threads = 2;
  long preview = -1;
  bool no_progress = false;
};

std::string read_text(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error(path + ": cannot open");
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

int run_sim(const SimCliOptions& o) {
  sim::SimOptions so;
  so.scenario_text = read_text(o.scenario);
  so.rig_text = read_text(o.rig);
  if (o.seed_given) so.seed = o.seed;
  if (o.duration > 0.0) so.duration_s = o.duration;
  so.threads = o.threads;
  sim::Scenario scenario = sim::parse_scenario(so.scenario_text, o.scenario);
  core::Rig rig = config::parse_rig(so.rig_text, o.rig);
  std::fprintf(stderr, "pitseg sim: %s, building the world ...\n", scenario.name.c_str());
  sim::Simulator simulator(std::move(scenario), std::move(rig), so);
  const auto& b = simulator.bounds();
  const auto& hf = simulator.terrain();
  std::printf("scenario  %s (seed %llu)\n", simulator.scenario().name.c_str(),
              static_cast<unsigned long long>(simulator.seed()));
  std::printf("world     %.0f x %.0f m, %zu x %zu nodes at %.2f m, %zu objects, built in %.1f s\n",
              b.xmax - b.xmin, b.ymax - b.ymin, hf.nodes_x(), hf.nodes_y(), hf.cell(),
              simulator.objects().instances().size(), simulator.world_build_seconds());
  for (const sim::RunKind kind : {sim::RunKind::kSurvey, sim::RunKind::kLive}) {
    if (kind == sim::RunKind::kSurvey && o.live_only) continue;
    if (kind == sim::RunKind::kLive && o.survey_only) continue;
    const std::string dir = o.out + "/" + sim::to_string(kind);
    ProgressBar bar(std::string("sim ") + sim::to_string(kind), simulator.frame_count(kind),
                    !o.no_progress);
    const sim::RunSummary s =
        simulator.write_run(kind, dir, [&](std::size_t done, std::size_t) { bar.update(done); });
    bar.finish();
    const double rays = static_cast<double>(s.frames) * 78750.0;
    std::printf("%-7s   %s: %zu frames, %llu valid points (%.1f %%), %zu nav epochs, %zu CAN frames\n",
                sim::to_string(kind), dir.c_str(), s.frames,
                static_cast<unsigned long long>(s.valid_points),
                rays > 0 ? 100.0 * static_cast<double>(s.valid_points) / rays : 0.0, s.nav_epochs,
                s.can_frames);
    std::printf("          %.1f s wall, %.2f frames/s, %.2f M rays/s (%d threads)\n", s.seconds,
                static_cast<double>(s.frames) / s.seconds, rays / s.seconds * 1e-6, o.threads);
    if (o.preview >= 0 && static_cast<std::size_t>(o.preview) < s.frames) {
      const std::string png = dir + "/preview_" + std::to_string(o.preview) + ".png";
      sim::write_birdseye(simulator, kind, static_cast<std::size_t>(o.preview), png);
      std::printf("          preview %s\n", png.c_str());
    }
  }
  return 0;
}

}  // namespace

void add_sim_command(CLI::App& app) {
  auto opts = std::make_shared<SimCliOptions>();
  CLI::App* cmd = app.add_subcommand(
      "sim", "Simulate an open-pit mine drive: survey and live recordings (M1 pcap, CGI-610 logs, "
             "ground truth), deterministic per seed");
  cmd->add_option("scenario", opts->scenario, "scenario YAML (config/scenarios/*.yaml)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--rig", opts->rig, "rig YAML (extrinsics, site origin)")
      ->capture_default_str()
      ->check(CLI::ExistingFile);
  cmd->add_option("--out", opts->out, "output folder (gets survey/ and live/)")->required();
  cmd->add_option("--seed", opts->seed, "master seed (default: the scenario's)")
      ->each([opts](const std::string&) { opts->seed_given = true; });
  cmd->add_option("--duration", opts->duration, "live drive length in seconds (default: the scenario's)")
      ->check(CLI::Range(0.1, 3600.0));
  auto* so = cmd->add_flag("--survey-only", opts->survey_only, "write only the survey run");
  auto* lo = cmd->add_flag("--live-only", opts->live_only, "write only the live run");
  so->excludes(lo);
  cmd->add_option("--threads", opts->threads, "worker threads (output does not depend on it)")
      ->capture_default_str()
      ->check(CLI::Range(1, 64));
  cmd->add_option("--preview", opts->preview, "write a bird's-eye PNG of this frame of each run");
  cmd->add_flag("--no-progress", opts->no_progress, "no progress bar");
  cmd->callback([opts]() {
    if (run_sim(*opts) != 0) throw CLI::RuntimeError(1);
  });
}

}  // namespace pitseg::tools
