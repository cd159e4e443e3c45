// pitseg_test_recording: writes the small analytic recording of tests/support/daemon_recording.hpp
// (lidar.pcap, nav.gpchc, nav.candump.log, rig.yaml) for the end-to-end scripts and by hand:
//   pitseg_test_recording <dir> [frames] [speed_mps] [nav_margin_s]
// nav_margin_s: nav starts this long before the lidar and ends this long after (default 1; 0 for
// recordings replayed in a loop, so that passes join without overlapping nav).
#include <cstdio>
#include <cstdlib>
#include <string>

#include "support/daemon_recording.hpp"

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s <dir> [frames] [speed_mps] [nav_margin_s]\n", argv[0]);
    return 2;
  }
  pitseg::test::RecordingSpec s;
  s.with_can = true;
  if (argc > 2) s.frames = std::atoi(argv[2]);
  if (argc > 3) s.speed_mps = std::atof(argv[3]);
  if (argc > 4) s.nav_lead_s = s.nav_tail_s = std::atof(argv[4]);
  const auto stamps = pitseg::test::write_recording(argv[1], s);
  std::printf("wrote %zu frames to %s\n", stamps.size(), argv[1]);
  return 0;
}
