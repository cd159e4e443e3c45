#pragma once
// The nav thread: a byte source (serial port, pty, capture) -> StreamParser, or a CAN frame
// source (SocketCAN, cannelloni, candump log) -> CanEpochAssembler; each epoch becomes a
// PoseSample (PoseConverter) on the nav ring to the core, which owns the PoseBuffer.

#include <array>
#include <memory>
#include <string>

#include "pitseg/core/rig.hpp"
#include "pitseg/drivers/can/frame_source.hpp"
#include "pitseg/drivers/cgi610/can_decoder.hpp"
#include "pitseg/drivers/cgi610/pose_converter.hpp"
#include "pitseg/drivers/cgi610/stream_parser.hpp"
#include "pitseg/drivers/serial/byte_source.hpp"
#include "shared.hpp"

namespace pitseg::daemon::detail {

class NavInput final : public drivers::cgi610::NavSink {
 public:
  /// Opens the source. Throws naming the device, interface, address or file.
  NavInput(Shared& s, const core::Rig& rig);
  ~NavInput() override;
  NavInput(const NavInput&) = delete;
  NavInput& operator=(const NavInput&) = delete;

  void run();
  void on_sample(const drivers::cgi610::NavSample& sample) noexcept override;

  [[nodiscard]] const std::string& description() const noexcept { return description_; }

 private:
  void open_source();
  bool deliver(const drivers::cgi610::NavSample& sample) noexcept;
  bool flush_batch() noexcept;
  void mirror_stats() noexcept;
  void run_bytes();
  void run_can();

  Shared& s_;
  drivers::cgi610::PoseConverter converter_;
  drivers::cgi610::StreamParser parser_;
  drivers::cgi610::CanConfig can_config_;
  drivers::cgi610::CanEpochAssembler can_;
  std::unique_ptr<drivers::serial::ByteSource> bytes_;
  std::unique_ptr<drivers::can::CanFrameSource> frames_;
  bool candump_ = false;
  std::string description_;
  std::array<drivers::cgi610::NavSample, 32> batch_{};  // samples of one chunk, delivered after feed()
  std::size_t batch_count_ = 0;
  std::uint64_t batch_overflow_ = 0;
  std::int64_t pass_ = 0;
  std::uint64_t can_rejected_base_ = 0;
};

}  // namespace pitseg::daemon::detail
