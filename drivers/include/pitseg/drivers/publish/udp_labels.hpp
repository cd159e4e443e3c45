#pragma once
/// @file
/// Labels over UDP (publish/wire.h, docs/outputs.md): the pure datagram encoder/decoder, the
/// publisher the daemon uses, and the receiver that reassembles frames for consumers.

#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "pitseg/drivers/publish/wire.h"

namespace pitseg::drivers::publish {

/// Label bytes one LABELS datagram of max_datagram bytes carries.
[[nodiscard]] constexpr std::size_t labels_per_datagram(std::size_t max_datagram) noexcept {
  return max_datagram - sizeof(pitseg_udp_header) - sizeof(pitseg_udp_labels);
}

/// Writes a LABELS datagram into out (size >= 40 + labels.size()); returns the bytes written.
/// Allocates: no. Thread-safe.
std::size_t encode_labels(std::span<std::uint8_t> out, std::uint64_t epoch, std::uint64_t frame_sequence,
                          std::uint32_t datagram_index, std::uint32_t first_point,
                          std::span<const std::uint8_t> labels) noexcept;
/// Writes a FRAME_END datagram (header + end). Returns the bytes written (128).
std::size_t encode_frame_end(std::span<std::uint8_t> out, std::uint64_t epoch, std::uint64_t frame_sequence,
                             const pitseg_udp_frame_end& end) noexcept;
/// Writes a STATUS datagram (header + status). Returns the bytes written (288).
std::size_t encode_status(std::span<std::uint8_t> out, std::uint64_t epoch, std::uint64_t frames_published,
                          const pitseg_status& status) noexcept;

enum class DatagramStatus : std::uint8_t {
  kOk,
  kTooShort,    ///< shorter than the header, or than header_size + payload_size
  kBadMagic,
  kBadVersion,
  kBadType,
  kBadPayload,  ///< payload size does not match the type (or point_count)
};
[[nodiscard]] const char* to_string(DatagramStatus s) noexcept;

/// One decoded datagram; labels points into the input.
struct Datagram {
  pitseg_udp_header header{};
  pitseg_udp_labels labels_prefix{};
  std::span<const std::uint8_t> labels;
  pitseg_udp_frame_end end{};
  pitseg_status status{};
};

/// Checks and decodes one datagram. Allocates: no. Thread-safe.
[[nodiscard]] DatagramStatus decode_datagram(std::span<const std::uint8_t> bytes, Datagram& out) noexcept;

struct UdpPublisherConfig {
  std::string address = "127.0.0.1";  ///< destination IPv4, unicast or multicast (224.0.0.0/4)
  std::uint16_t port = PITSEG_UDP_DEFAULT_PORT;
  std::string multicast_interface;    ///< local IPv4 for multicast output ("" = the routing table's)
  int ttl = 1;                        ///< multicast hops
  bool multicast_loop = true;         ///< deliver multicast to listeners on this host too
  std::size_t max_datagram = PITSEG_UDP_DEFAULT_DATAGRAM;  ///< UDP payload bytes, 64 .. 1399
  int send_buffer_bytes = 4 << 20;    ///< SO_SNDBUF request
};

struct UdpPublisherStats {
  std::uint64_t frames = 0;
  std::uint64_t datagrams = 0;        ///< sent
  std::uint64_t bytes = 0;
  std::uint64_t status_messages = 0;
  std::uint64_t send_errors = 0;      ///< datagrams not sent (full socket buffer, no route, ...)
};

/// Sends frames as LABELS datagrams then FRAME_END, batched with sendmmsg on a non-blocking
/// socket: a full socket buffer drops and counts, it never blocks. Not thread-safe. The
/// constructor throws std::runtime_error naming the address when the socket cannot be set up,
/// std::invalid_argument for a bad address or max_datagram.
class UdpLabelPublisher {
 public:
  UdpLabelPublisher(const UdpPublisherConfig& config, std::uint64_t writer_epoch);
  ~UdpLabelPublisher();
  UdpLabelPublisher(const UdpLabelPublisher&) = delete;
  UdpLabelPublisher& operator=(const UdpLabelPublisher&) = delete;

  /// Sends the frame; end's total_points, label_datagrams and labels_crc32 are filled in.
  /// Returns the datagrams sent. Allocates: no.
  std::size_t publish_frame(std::uint64_t frame_sequence, pitseg_udp_frame_end end,
                            std::span<const std::uint8_t> labels) noexcept;
  /// One STATUS datagram. Allocates: no.
  bool publish_status(std::uint64_t frames_published, const pitseg_status& status) noexcept;

  [[nodiscard]] const UdpPublisherStats& stats() const noexcept { return stats_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  UdpPublisherStats stats_;
};

struct UdpReceiverConfig {
  std::string bind_address = "0.0.0.0";
  std::uint16_t port = PITSEG_UDP_DEFAULT_PORT;  ///< 0 picks a free port (tests)
  std::string multicast_group;        ///< join this group when set
  std::string multicast_interface;    ///< local IPv4 for the join ("" = any)
  std::uint32_t max_points = 157'500; ///< largest frame accepted
  std::size_t frames_in_flight = 4;   ///< frames reassembled at once (older ones are given up)
  int receive_buffer_bytes = 8 << 20;
};

/// A reassembled frame handed to the callback; labels valid during the call.
struct ReceivedFrame {
  std::uint64_t epoch = 0;
  std::uint64_t frame_sequence = 0;
  pitseg_udp_frame_end end{};
  std::span<const std::uint8_t> labels;  ///< end.total_points bytes (missing parts are zero)
  std::uint32_t datagrams_received = 0;
  bool complete = false;                 ///< every LABELS datagram arrived and the CRC matches
  bool crc_ok = false;
};

struct UdpReceiverStats {
  std::uint64_t datagrams = 0;
  std::uint64_t bad_datagrams = 0;    ///< failed decode_datagram
  std::uint64_t frames_complete = 0;
  std::uint64_t frames_incomplete = 0;  ///< ended with datagrams missing or a CRC mismatch
  std::uint64_t frames_abandoned = 0;   ///< evicted before their FRAME_END (end lost)
  std::uint64_t status_messages = 0;
  std::uint64_t out_of_range = 0;     ///< labels beyond max_points
  std::uint64_t epoch_changes = 0;    ///< the publisher restarted
};

/// Receives and reassembles label frames. Not thread-safe. Allocates in the constructor only.
/// The constructor throws std::runtime_error naming the address and port when it cannot bind.
class UdpLabelReceiver {
 public:
  using FrameFn = std::function<void(const ReceivedFrame&)>;
  using StatusFn = std::function<void(std::uint64_t epoch, const pitseg_status&)>;

  explicit UdpLabelReceiver(const UdpReceiverConfig& config);
  ~UdpLabelReceiver();
  UdpLabelReceiver(const UdpLabelReceiver&) = delete;
  UdpLabelReceiver& operator=(const UdpLabelReceiver&) = delete;

  /// Waits up to timeout_ms for datagrams, handles all that are queued, calls on_frame for every
  /// frame whose FRAME_END arrived (or that was given up, complete = false) and on_status for
  /// STATUS datagrams. Returns the datagrams handled.
  std::size_t poll(int timeout_ms, const FrameFn& on_frame, const StatusFn& on_status = {});

  [[nodiscard]] std::uint16_t port() const noexcept;
  [[nodiscard]] const UdpReceiverStats& stats() const noexcept { return stats_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  UdpReceiverStats stats_;
};

}  // namespace pitseg::drivers::publish
