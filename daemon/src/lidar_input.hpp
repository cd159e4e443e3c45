#pragma once
// The lidar thread: a packet source (UDP, or a paced pcap) -> rsm1::Receiver -> frame pool ->
// ready ring. The pool is the FrameSink: an empty pool makes the assembler drop the frame (and
// count it); nothing blocks, nothing allocates.

#include <array>
#include <memory>
#include <string>

#include "pitseg/drivers/net/packet_source.hpp"
#include "pitseg/drivers/rsm1/receiver.hpp"
#include "pitseg/drivers/rsm1/wire.hpp"
#include "shared.hpp"

namespace pitseg::daemon::detail {

class LidarInput final : public drivers::rsm1::FrameSink {
 public:
  /// Opens the source (binds the sockets, opens the pcap). Throws naming the address or file.
  explicit LidarInput(Shared& s);
  ~LidarInput() override;
  LidarInput(const LidarInput&) = delete;
  LidarInput& operator=(const LidarInput&) = delete;

  void run();

  core::Frame* acquire_frame() noexcept override;
  void frame_ready(core::Frame& frame) noexcept override;

  [[nodiscard]] const std::string& description() const noexcept { return description_; }

 private:
  void open_source();
  void mirror_stats() noexcept;
  bool replay_step(drivers::net::Datagram& d) noexcept;

  Shared& s_;
  std::unique_ptr<drivers::net::PacketSource> source_;
  std::unique_ptr<drivers::rsm1::Receiver> receiver_;
  std::string description_;
  std::uint16_t msop_port_ = 0;
  std::uint32_t spare_[64] = {};  // frames the ready ring refused (cannot happen: sized to the pool)
  std::size_t spare_count_ = 0;
  std::int64_t pass_ = 0;         // replay loop pass
  std::array<std::uint8_t, drivers::rsm1::kMsopLen> patched_{};
};

}  // namespace pitseg::daemon::detail
