#include "nav_input.hpp"

#include <spdlog/spdlog.h>

#include <fstream>
#include <stdexcept>

#include "pitseg/daemon/clock.hpp"
#include "pitseg/drivers/can/candump.hpp"
#include "pitseg/drivers/can/cannelloni.hpp"
#include "pitseg/drivers/can/socketcan.hpp"
#include "pitseg/drivers/cgi610/capture_source.hpp"
#include "pitseg/drivers/serial/serial_port.hpp"

namespace pitseg::daemon::detail {

namespace cgi = drivers::cgi610;
namespace can = drivers::can;
namespace serial = drivers::serial;
using config::NavSource;

namespace {

cgi::StreamParserConfig parser_config(const core::Rig& rig) {
  cgi::StreamParserConfig p;
  p.leap_seconds = rig.leap_seconds;
  return p;
}

cgi::CanConfig can_config(const config::NavInputConfig& n, const core::Rig& rig) {
  cgi::CanConfig c;
  c.protocol = n.can_protocol == "v1" ? cgi::CanProtocol::kV1 : cgi::CanProtocol::kV2;
  c.order = n.can_byte_order == "motorola" ? can::ByteOrder::kMotorola : can::ByteOrder::kIntel;
  c.ids.base = n.can_base_id;
  c.extended_ids = n.can_extended_ids;
  c.leap_seconds = rig.leap_seconds;
  return c;
}


}  // namespace

NavInput::NavInput(Shared& s, const core::Rig& rig)
    : s_(s),
      converter_(rig),
      parser_(parser_config(rig), *this),
      can_config_(can_config(s.cfg.nav, rig)),
      can_(can_config_) {
  open_source();
}

NavInput::~NavInput() = default;

void NavInput::open_source() {
  const config::NavInputConfig& n = s_.cfg.nav;
  bytes_.reset();
  frames_.reset();
  switch (n.source) {
    case NavSource::kNone:
      description_ = "nav none (every frame falls back)";
      break;
    case NavSource::kSerial: {
      serial::SerialPortConfig c;
      c.device = n.device;
      c.baud = n.baud;
      c.backoff_max = std::chrono::milliseconds(2000);
      bytes_ = std::make_unique<serial::SerialPort>(c);
      description_ = "nav serial " + n.device + " at " + std::to_string(n.baud) + " baud";
      break;
    }
    case NavSource::kSocketCan: {
      can::SocketCanConfig c;
      c.interface = n.can_interface;
      frames_ = std::make_unique<can::SocketCanSource>(c);
      description_ = "nav SocketCAN " + n.can_interface;
      break;
    }
    case NavSource::kCannelloni: {
      can::CannelloniReceiverConfig c;
      c.bind_address = n.cannelloni_bind;
      c.port = n.cannelloni_port;
      c.remote_address = n.cannelloni_remote;
      auto r = std::make_unique<can::CannelloniReceiver>(c);
      description_ = "nav cannelloni " + n.cannelloni_bind + ":" + std::to_string(r->port());
      frames_ = std::move(r);
      break;
    }
    case NavSource::kCapture: {
      candump_ = n.capture_format == "candump" || (n.capture_format == "auto" && can::looks_like_candump_log(n.capture));
      if (candump_) {
        can::CandumpSourceConfig c;
        c.path = n.capture;
        frames_ = std::make_unique<can::CandumpFileSource>(c);
      } else {
        bytes_ = std::make_unique<cgi::CaptureSource>(cgi::CaptureSourceConfig{n.capture, 0.0, 1024});
      }
      description_ = std::string("nav replay ") + (candump_ ? "candump log " : "serial capture ") + n.capture;
      break;
    }
  }
}

void NavInput::on_sample(const cgi::NavSample& sample) noexcept {
  if (batch_count_ < batch_.size()) {
    batch_[batch_count_++] = sample;
  } else {
    ++batch_overflow_;
    s_.counters.add(Ctr::kNavRingFull);
  }
}

bool NavInput::deliver(const cgi::NavSample& sample) noexcept {
  const std::int64_t shift_us = pass_ * s_.loop_span_us;
  if (s_.cfg.mode == config::DaemonMode::kReplay) {
    if (!s_.clock.wait_until((sample.utc_us + shift_us) * 1000, s_.stop)) return false;
  }
  NavEntry e;
  e.pose = converter_.convert(sample);
  e.pose.utc_us += shift_us;
  e.arrival_mono_ns = mono_ns();
  s_.counters.add(Ctr::kNavSamples);
  if (!e.pose.usable) s_.counters.add(Ctr::kNavUnusable);
  if (!s_.nav.push(e)) {
    s_.counters.add(Ctr::kNavRingFull);
    return true;
  }
  s_.core_wake.set();
  return true;
}

bool NavInput::flush_batch() noexcept {
  for (std::size_t i = 0; i < batch_count_; ++i) {
    if (!deliver(batch_[i])) {
      batch_count_ = 0;
      return false;
    }
  }
  batch_count_ = 0;
  return true;
}

void NavInput::mirror_stats() noexcept {
  if (bytes_ != nullptr) {
    s_.counters.set(Ctr::kNavRejected, parser_.stats().rejected());
    if (auto* port = dynamic_cast<serial::SerialPort*>(bytes_.get()); port != nullptr) {
      s_.counters.set(Ctr::kNavLinkErrors, port->state().disconnects);
    }
  }
  if (frames_ != nullptr) {
    const cgi::CanAssemblerStats& a = can_.stats();
    const can::CanSourceStats& f = frames_->stats();
    s_.counters.set(Ctr::kNavRejected, a.short_frame + a.not_data + a.duplicate + a.time_backwards + f.malformed +
                                           f.bad_datagrams + f.truncated + f.bad_length + f.count_mismatch);
    s_.counters.set(Ctr::kNavLinkErrors, f.receive_errors);
  }
}

void NavInput::run_bytes() {
  const bool replay = s_.cfg.mode == config::DaemonMode::kReplay;
  serial::ByteChunk chunk;
  std::uint64_t n = 0;
  std::string last_error;
  while (!s_.stop.load(std::memory_order_relaxed)) {
    const serial::ReadStatus st = bytes_->read(chunk, std::chrono::milliseconds(20));
    if (st == serial::ReadStatus::kOk) {
      parser_.feed(chunk.bytes, chunk.stamp_ns);
      if (!flush_batch()) return;
      if ((++n & 15U) == 0) mirror_stats();
      continue;
    }
    if (st == serial::ReadStatus::kTimeout) {
      mirror_stats();
      if (bytes_->error() != last_error) {  // link state changes only, not per read
        last_error = bytes_->error();
        if (!last_error.empty()) spdlog::warn("nav: {}", last_error);
      }
      continue;
    }
    if (st == serial::ReadStatus::kError) spdlog::error("nav: {}", bytes_->error());
    parser_.finish();
    (void)flush_batch();
    if (replay && s_.cfg.replay.loop && st == serial::ReadStatus::kEnd && n > 0) {
      ++pass_;
      open_source();
      continue;
    }
    if (!replay && st == serial::ReadStatus::kError) s_.failed.store(true);
    return;
  }
}

void NavInput::run_can() {
  const bool replay = s_.cfg.mode == config::DaemonMode::kReplay;
  can::CanFrame f;
  cgi::NavSample sample;
  std::uint64_t n = 0;
  while (!s_.stop.load(std::memory_order_relaxed)) {
    const can::ReadStatus st = frames_->next(f, std::chrono::milliseconds(20));
    if (st == can::ReadStatus::kOk) {
      if (can_.add(f, sample) && !deliver(sample)) return;
      if ((++n & 63U) == 0) mirror_stats();
      continue;
    }
    if (st == can::ReadStatus::kTimeout) {
      mirror_stats();
      continue;
    }
    if (st == can::ReadStatus::kError) spdlog::error("nav: {}", frames_->error());
    if (can_.flush(sample)) (void)deliver(sample);
    if (replay && s_.cfg.replay.loop && st == can::ReadStatus::kEnd && n > 0) {
      ++pass_;
      can_ = cgi::CanEpochAssembler(can_config_);
      open_source();
      continue;
    }
    if (!replay && st == can::ReadStatus::kError) s_.failed.store(true);
    return;
  }
}

void NavInput::run() {
  if (bytes_ != nullptr) {
    run_bytes();
  } else if (frames_ != nullptr) {
    run_can();
  }
  mirror_stats();
  s_.nav_ended.store(true);
  s_.core_wake.set();
}

}  // namespace pitseg::daemon::detail
