// pitseg_test_recording: writes the small analytic recording of tests/support/daemon_recording.hpp
// (lidar.pcap, nav.gpchc, nav.candump.log, rig.yaml) for the end-to-end scripts and by hand:
//   pitseg_test_recording <dir> [frames] [speed_mps]
#include <cstdio>
#include <cstdlib>
#include <string>

#include "support/daemon_recording.hpp"

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s <dir> [frames] [speed_mps]\n", argv[0]);
    return 2;
  }
  pitseg::test::RecordingSpec s;
  s.with_can = true;
  if (argc > 2) s.frames = std::atoi(argv[2]);
  if (argc > 3) s.speed_mps = std::atof(argv[3]);
  const auto stamps = pitseg::test::write_recording(argv[1], s);
  std::printf("wrote %zu frames to %s\n", stamps.size(), argv[1]);
  return 0;
}
