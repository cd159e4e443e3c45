#include "pitseg/drivers/publish/shm_writer.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "seqlock.hpp"

namespace pitseg::drivers::publish {

namespace {

constexpr std::uint64_t round_up(std::uint64_t v, std::uint64_t a) noexcept { return (v + a - 1) / a * a; }

struct Layout {
  std::uint32_t labels = 0, x = 0, y = 0, z = 0, intensity = 0, time = 0;
  std::uint64_t stride = 0;
};

Layout layout_for(std::uint32_t max_points) noexcept {
  Layout l;
  std::uint64_t at = PITSEG_SHM_META_SIZE;
  auto take = [&](std::uint64_t bytes) {
    const auto off = static_cast<std::uint32_t>(at);
    at = round_up(at + bytes, PITSEG_SHM_ARRAY_ALIGN);
    return off;
  };
  const std::uint64_t n = max_points;
  l.labels = take(n);
  l.x = take(4 * n);
  l.y = take(4 * n);
  l.z = take(4 * n);
  l.intensity = take(n);
  l.time = take(4 * n);
  l.stride = round_up(at, 4096);
  return l;
}

std::int64_t clock_ns(clockid_t id) noexcept {
  timespec ts{};
  clock_gettime(id, &ts);
  return std::int64_t{ts.tv_sec} * 1'000'000'000 + ts.tv_nsec;
}

std::string errno_text() { return std::strerror(errno); }

// Tells readers of an existing segment that it is being replaced, then removes the name.
void retire_existing(const std::string& name) noexcept {
  const int fd = shm_open(name.c_str(), O_RDWR, 0);
  if (fd < 0) return;
  struct stat st {};
  if (fstat(fd, &st) == 0 && st.st_size >= static_cast<off_t>(sizeof(pitseg_shm_header))) {
    void* p = mmap(nullptr, sizeof(pitseg_shm_header), PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
    if (p != MAP_FAILED) {
      auto* h = static_cast<pitseg_shm_header*>(p);
      if (h->magic == PITSEG_SHM_MAGIC) detail::store_release(&h->writer_state, PITSEG_WRITER_ABANDONED);
      munmap(p, sizeof(pitseg_shm_header));
    }
  }
  close(fd);
  shm_unlink(name.c_str());
}

}  // namespace

std::uint64_t shm_segment_size(std::uint32_t slots, std::uint32_t max_points) noexcept {
  return PITSEG_SHM_HEADER_SIZE + std::uint64_t{slots} * layout_for(max_points).stride;
}

std::uint64_t make_writer_epoch() noexcept {
  const auto t = static_cast<std::uint64_t>(clock_ns(CLOCK_REALTIME));
  return (t & ~std::uint64_t{0xFFFF}) | (static_cast<std::uint64_t>(getpid()) & 0xFFFF);
}

ShmWriter::ShmWriter(const ShmWriterConfig& config) : config_(config) {
  const std::string& n = config_.name;
  if (n.size() < 2 || n[0] != '/' || n.find('/', 1) != std::string::npos || n.size() > 250) {
    throw std::invalid_argument("shared memory name '" + n + "': expected '/name' without further '/'");
  }
  if (config_.slots == 0 || config_.max_points == 0) {
    throw std::invalid_argument("shared memory '" + n + "': slots and max_points must be positive");
  }
  const Layout l = layout_for(config_.max_points);
  size_ = shm_segment_size(config_.slots, config_.max_points);
  retire_existing(n);
  const int fd = shm_open(n.c_str(), O_RDWR | O_CREAT | O_EXCL, config_.mode);
  if (fd < 0) throw std::runtime_error("shared memory '" + n + "': cannot create (" + errno_text() + ")");
  // shm_open applies the umask; readers need the configured mode.
  (void)fchmod(fd, config_.mode);
  if (ftruncate(fd, static_cast<off_t>(size_)) != 0) {
    const std::string e = errno_text();
    close(fd);
    shm_unlink(n.c_str());
    throw std::runtime_error("shared memory '" + n + "': cannot size to " + std::to_string(size_) +
                             " bytes (" + e + ")");
  }
  void* p = mmap(nullptr, size_, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
  close(fd);
  if (p == MAP_FAILED) {
    const std::string e = errno_text();
    shm_unlink(n.c_str());
    throw std::runtime_error("shared memory '" + n + "': cannot map (" + e + ")");
  }
  base_ = static_cast<std::uint8_t*>(p);
  header_ = reinterpret_cast<pitseg_shm_header*>(base_);
  // A fresh object reads as zeros; fill the layout, then publish magic last.
  pitseg_shm_header& h = *header_;
  h.version = PITSEG_SHM_VERSION;
  h.header_size = PITSEG_SHM_HEADER_SIZE;
  h.slot_count = config_.slots;
  h.max_points = config_.max_points;
  h.meta_size = PITSEG_SHM_META_SIZE;
  h.slot_stride = l.stride;
  h.total_size = size_;
  h.labels_offset = l.labels;
  h.x_offset = l.x;
  h.y_offset = l.y;
  h.z_offset = l.z;
  h.intensity_offset = l.intensity;
  h.time_offset = l.time;
  epoch_ = make_writer_epoch();
  h.writer_epoch = epoch_;
  h.writer_pid = getpid();
  h.writer_start_real_ns = clock_ns(CLOCK_REALTIME);
  h.latest_slot = PITSEG_SHM_NO_SLOT;
  h.heartbeat_mono_ns = clock_ns(CLOCK_MONOTONIC);
  detail::store_release(&h.writer_state, PITSEG_WRITER_RUNNING);
  detail::store_release(&h.magic, PITSEG_SHM_MAGIC);
}

ShmWriter::~ShmWriter() {
  if (base_ == nullptr) return;
  mark_stopped();
  munmap(base_, size_);
}

void ShmWriter::mark_stopped() noexcept {
  if (header_ != nullptr) detail::store_release(&header_->writer_state, PITSEG_WRITER_STOPPED);
}

std::uint8_t* ShmWriter::slot(std::uint32_t k) const noexcept {
  return base_ + PITSEG_SHM_HEADER_SIZE + std::uint64_t{k} * header_->slot_stride;
}

void ShmWriter::publish(const ShmFrame& f, std::int64_t publish_real_ns, std::int64_t publish_mono_ns) noexcept {
  pitseg_shm_header& h = *header_;
  const std::uint32_t k = next_slot_;
  next_slot_ = (next_slot_ + 1) % h.slot_count;
  std::uint8_t* s = slot(k);
  auto* meta = reinterpret_cast<pitseg_slot_meta*>(s);

  std::uint32_t n = f.meta.point_count;
  if (n > h.max_points) {
    ++truncated_;
    n = h.max_points;
  }
  pitseg_slot_meta m = f.meta;
  m.point_count = n;
  m.publish_index = written_;
  m.publish_real_ns = publish_real_ns;
  m.publish_mono_ns = publish_mono_ns;

  detail::seq_begin(&meta->seq);
  // Everything after the counter (point_count shares its 8-byte word), then the arrays.
  detail::store_release(&meta->point_count, m.point_count);
  detail::store_words(s + 8, reinterpret_cast<const std::uint8_t*>(&m) + 8, sizeof(m) - 8);
  auto put = [&](std::uint32_t off, const void* src, std::size_t have, std::size_t elem) {
    const std::size_t want = std::size_t{n} * elem;
    const std::size_t take = std::min(have * elem, want);
    if (take > 0) detail::store_words(s + off, src, take);
    if (take < want) {
      // Zero the rest (release stores, like the data).
      static constexpr std::uint8_t kZeros[512] = {};
      for (std::size_t at = take; at < want; at += sizeof(kZeros)) {
        detail::store_words(s + off + at, kZeros, std::min(sizeof(kZeros), want - at));
      }
    }
  };
  put(h.labels_offset, f.labels.data(), f.labels.size(), 1);
  put(h.x_offset, f.x.data(), f.x.size(), 4);
  put(h.y_offset, f.y.data(), f.y.size(), 4);
  put(h.z_offset, f.z.data(), f.z.size(), 4);
  put(h.intensity_offset, f.intensity.data(), f.intensity.size(), 1);
  put(h.time_offset, f.time_us.data(), f.time_us.size(), 4);
  detail::seq_end(&meta->seq);

  ++written_;
  detail::store_release(&h.latest_slot, k);
  detail::store_release(&h.frames_written, written_);
  detail::store_release(&h.heartbeat_mono_ns, publish_mono_ns);
}

void ShmWriter::heartbeat(std::int64_t mono_ns) noexcept {
  detail::store_release(&header_->heartbeat_mono_ns, mono_ns);
}

void ShmWriter::write_status(const pitseg_status& status) noexcept {
  detail::seq_begin(&header_->status_seq);
  detail::store_words(&header_->status, &status, sizeof(status));
  detail::seq_end(&header_->status_seq);
}

}  // namespace pitseg::drivers::publish
