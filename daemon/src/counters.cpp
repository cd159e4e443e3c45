#include "pitseg/daemon/counters.hpp"

namespace pitseg::daemon {

const CounterInfo& counter_info(Ctr c) noexcept {
  static constexpr std::array<CounterInfo, kCounterCount> kInfo = {{
      {"frames received", false},
      {"frames published", false},
      {"frames skipped (core behind: newest frame won)", true},
      {"frames dropped (no free buffer)", true},
      {"frames incomplete (packets missing)", true},
      {"frames labelled by the fallback", false},
      {"core deadline misses", true},
      {"core ticks", false},
      {"frames segmented before nav covered them (extrapolated)", true},
      {"MSOP packets", false},
      {"MSOP packets missing", true},
      {"lidar datagrams", false},
      {"MSOP datagrams with a wrong length", true},
      {"MSOP datagrams with a wrong magic", true},
      {"DIFOP datagrams rejected", true},
      {"datagrams to other ports", true},
      {"MSOP packets with an impossible sequence number", true},
      {"duplicate MSOP packets", true},
      {"MSOP packets too late for their frame", true},
      {"MSOP packets off their frame's timeline (corrupt sequence, time or mode)", true},
      {"lidar source errors", true},
      {"nav samples", false},
      {"nav samples without a usable pose", true},
      {"nav sentences/frames rejected (checksum, CRC, format)", true},
      {"nav samples dropped (ring full)", true},
      {"nav link errors (disconnects, socket errors)", true},
      {"UDP label datagrams sent", false},
      {"UDP datagrams not sent", true},
      {"label files not written", true},
      {"frames cut to the shared-memory slot size", true},
      {"map tiles that failed to load", true},
  }};
  return kInfo[static_cast<std::size_t>(c)];
}

}  // namespace pitseg::daemon
