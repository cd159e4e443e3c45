#include "pitseg/drivers/publish/shm_reader.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include <new>
#include <string>

#include "seqlock.hpp"

namespace {

using pitseg::drivers::publish::detail::load_acquire;
using pitseg::drivers::publish::detail::load_words;

constexpr std::int64_t kDefaultStaleNs = 500'000'000;
constexpr std::int64_t kReopenIntervalNs = 100'000'000;  // name look-ups while absent or stale
constexpr int kAttempts = 4;

std::int64_t mono_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return std::int64_t{ts.tv_sec} * 1'000'000'000 + ts.tv_nsec;
}

struct Mapping {
  const std::uint8_t* base = nullptr;
  std::size_t size = 0;
  dev_t dev = 0;
  ino_t ino = 0;
  [[nodiscard]] const pitseg_shm_header& header() const noexcept {
    return *reinterpret_cast<const pitseg_shm_header*>(base);
  }
  void unmap() noexcept {
    if (base != nullptr) munmap(const_cast<std::uint8_t*>(base), size);
    base = nullptr;
    size = 0;
  }
};

// Checks that the layout a header announces fits the object and is self-consistent.
bool layout_ok(const pitseg_shm_header& h, std::size_t size) noexcept {
  if (load_acquire(&h.magic) != PITSEG_SHM_MAGIC || h.version != PITSEG_SHM_VERSION) return false;
  if (h.header_size != PITSEG_SHM_HEADER_SIZE || h.meta_size != PITSEG_SHM_META_SIZE) return false;
  if (h.slot_count == 0 || h.slot_count > 1024 || h.max_points == 0 || h.max_points > (1U << 24)) return false;
  const std::uint64_t n = h.max_points;
  const std::uint64_t stride = h.slot_stride;
  auto fits = [&](std::uint32_t off, std::uint64_t elem) {
    return off >= PITSEG_SHM_META_SIZE && off % 8 == 0 && off + n * elem <= stride;
  };
  if (!fits(h.labels_offset, 1) || !fits(h.x_offset, 4) || !fits(h.y_offset, 4) ||
      !fits(h.z_offset, 4) || !fits(h.intensity_offset, 1) || !fits(h.time_offset, 4)) {
    return false;
  }
  const std::uint64_t total = std::uint64_t{PITSEG_SHM_HEADER_SIZE} + stride * h.slot_count;
  return total == h.total_size && total <= size;
}

// Opens and maps the segment of that name; false (nothing mapped) when absent or invalid.
bool map_segment(const std::string& name, Mapping& out) noexcept {
  const int fd = shm_open(name.c_str(), O_RDONLY, 0);
  if (fd < 0) return false;
  struct stat st {};
  if (fstat(fd, &st) != 0 || st.st_size < static_cast<off_t>(PITSEG_SHM_HEADER_SIZE)) {
    close(fd);
    return false;
  }
  const auto size = static_cast<std::size_t>(st.st_size);
  void* p = mmap(nullptr, size, PROT_READ, MAP_SHARED, fd, 0);
  close(fd);
  if (p == MAP_FAILED) return false;
  Mapping m;
  m.base = static_cast<const std::uint8_t*>(p);
  m.size = size;
  m.dev = st.st_dev;
  m.ino = st.st_ino;
  if (!layout_ok(m.header(), size)) {
    m.unmap();
    return false;
  }
  out = m;
  return true;
}

// Whether the name now refers to a different object than the one mapped.
bool name_moved(const std::string& name, const Mapping& m) noexcept {
  const int fd = shm_open(name.c_str(), O_RDONLY, 0);
  if (fd < 0) return false;
  struct stat st {};
  const bool moved = fstat(fd, &st) == 0 && (st.st_dev != m.dev || st.st_ino != m.ino);
  close(fd);
  return moved;
}

}  // namespace

struct pitseg_reader {
  std::string name;
  std::int64_t stale_ns = kDefaultStaleNs;
  Mapping map;
  std::uint64_t epoch = 0;
  bool have_last = false;
  std::uint64_t last_index = 0;  // publish_index of the last frame returned
  std::int64_t last_lookup_ns = 0;
  std::uint64_t missed = 0;
  std::uint64_t retries = 0;

  bool lookup_due() noexcept {
    const std::int64_t now = mono_ns();
    if (last_lookup_ns != 0 && now - last_lookup_ns < kReopenIntervalNs) return false;
    last_lookup_ns = now;
    return true;
  }

  void adopt(const Mapping& m) noexcept {
    map.unmap();
    map = m;
    epoch = map.header().writer_epoch;
    have_last = false;
  }

  [[nodiscard]] bool unread_frames() const noexcept {
    const std::uint64_t written = load_acquire(&map.header().frames_written);
    return written > 0 && (!have_last || written > last_index + 1);
  }

  // OK (attached, writer alive), STALE, WRITER_RESTARTED or NOT_AVAILABLE.
  pitseg_read_status check() noexcept {
    if (map.base == nullptr) {
      if (!lookup_due()) return PITSEG_READ_NOT_AVAILABLE;
      Mapping m;
      if (!map_segment(name, m)) return PITSEG_READ_NOT_AVAILABLE;
      const bool seen_before = epoch != 0;
      const std::uint64_t old_epoch = epoch;
      adopt(m);
      if (seen_before && epoch != old_epoch) return PITSEG_READ_WRITER_RESTARTED;
    }
    const pitseg_shm_header& h = map.header();
    const std::uint32_t state = load_acquire(&h.writer_state);
    if (state == PITSEG_WRITER_ABANDONED) {
      // The new writer marks the old segment abandoned, then unlinks the name and creates its own:
      // in between, the name still holds this very segment. That is no restart yet.
      Mapping m;
      if (!map_segment(name, m)) {
        map.unmap();  // keep epoch: the next writer found is a restart
        return PITSEG_READ_NOT_AVAILABLE;
      }
      if (m.header().writer_epoch == epoch) {
        m.unmap();
        return PITSEG_READ_STALE;
      }
      adopt(m);
      return PITSEG_READ_WRITER_RESTARTED;
    }
    const std::int64_t age = mono_ns() - load_acquire(&h.heartbeat_mono_ns);
    // A writer that stopped cleanly leaves its last frames readable: hand out what this reader
    // has not seen yet, then report STALE.
    if (state == PITSEG_WRITER_STOPPED && unread_frames()) return PITSEG_READ_OK;
    if (state != PITSEG_WRITER_RUNNING || age > stale_ns) {
      if (lookup_due() && name_moved(name, map)) {
        Mapping m;
        if (map_segment(name, m) && m.header().writer_epoch != epoch) {
          adopt(m);
          return PITSEG_READ_WRITER_RESTARTED;
        }
        m.unmap();
      }
      return PITSEG_READ_STALE;
    }
    return PITSEG_READ_OK;
  }
};

extern "C" {

pitseg_reader* pitseg_reader_open(const char* name, std::int64_t stale_after_ns) {
  if (name == nullptr) return nullptr;
  auto* r = new (std::nothrow) pitseg_reader;
  if (r == nullptr) return nullptr;
  try {
    r->name = name;
  } catch (...) {
    delete r;
    return nullptr;
  }
  if (stale_after_ns > 0) r->stale_ns = stale_after_ns;
  return r;
}

void pitseg_reader_close(pitseg_reader* r) {
  if (r == nullptr) return;
  r->map.unmap();
  delete r;
}

pitseg_read_status pitseg_reader_attach(pitseg_reader* r) {
  if (r == nullptr) return PITSEG_READ_BAD_ARGUMENT;
  if (r->map.base != nullptr) return PITSEG_READ_OK;
  const pitseg_read_status s = r->check();
  if (s == PITSEG_READ_WRITER_RESTARTED) return s;
  return r->map.base != nullptr ? PITSEG_READ_OK : s;
}

pitseg_read_status pitseg_reader_read_latest(pitseg_reader* r, pitseg_frame_buffers* out) {
  if (r == nullptr || out == nullptr) return PITSEG_READ_BAD_ARGUMENT;
  const pitseg_read_status st = r->check();
  if (st != PITSEG_READ_OK) return st;
  const pitseg_shm_header& h = r->map.header();
  const std::uint64_t written = load_acquire(&h.frames_written);
  if (written == 0 || (r->have_last && written == r->last_index + 1)) return PITSEG_READ_NO_NEW_FRAME;
  const bool any_array = out->labels != nullptr || out->x != nullptr || out->y != nullptr ||
                         out->z != nullptr || out->intensity != nullptr || out->time_us != nullptr;
  for (int attempt = 0; attempt < kAttempts; ++attempt) {
    const std::uint32_t k = load_acquire(&h.latest_slot);
    if (k >= h.slot_count) return PITSEG_READ_NO_NEW_FRAME;
    const std::uint8_t* s = r->map.base + h.header_size + std::uint64_t{k} * h.slot_stride;
    const auto* seq = reinterpret_cast<const std::uint32_t*>(s);
    const std::uint32_t before = load_acquire(seq);
    if ((before & 1U) != 0) {
      ++r->retries;
      continue;
    }
    pitseg_slot_meta meta;
    load_words(&meta, s, sizeof(meta));
    const std::uint32_t n = meta.point_count;
    if (n > h.max_points) {  // only a torn copy can say this
      ++r->retries;
      continue;
    }
    if (any_array && out->capacity < n) return PITSEG_READ_BAD_ARGUMENT;
    if (out->labels != nullptr) load_words(out->labels, s + h.labels_offset, n);
    if (out->x != nullptr) load_words(out->x, s + h.x_offset, std::size_t{n} * 4);
    if (out->y != nullptr) load_words(out->y, s + h.y_offset, std::size_t{n} * 4);
    if (out->z != nullptr) load_words(out->z, s + h.z_offset, std::size_t{n} * 4);
    if (out->intensity != nullptr) load_words(out->intensity, s + h.intensity_offset, n);
    if (out->time_us != nullptr) load_words(out->time_us, s + h.time_offset, std::size_t{n} * 4);
    if (load_acquire(seq) != before) {
      ++r->retries;
      continue;
    }
    if (r->have_last && meta.publish_index <= r->last_index) return PITSEG_READ_NO_NEW_FRAME;
    if (r->have_last) r->missed += meta.publish_index - r->last_index - 1;
    r->have_last = true;
    r->last_index = meta.publish_index;
    meta.seq = before;
    out->meta = meta;
    return PITSEG_READ_OK;
  }
  return PITSEG_READ_TORN;
}

pitseg_read_status pitseg_reader_read_status(pitseg_reader* r, pitseg_status* out) {
  if (r == nullptr || out == nullptr) return PITSEG_READ_BAD_ARGUMENT;
  const pitseg_read_status st = r->check();
  if (st != PITSEG_READ_OK && st != PITSEG_READ_STALE) return st;
  const pitseg_shm_header& h = r->map.header();
  for (int attempt = 0; attempt < 64; ++attempt) {
    const std::uint32_t before = load_acquire(&h.status_seq);
    if ((before & 1U) != 0) continue;
    pitseg_status s;
    load_words(&s, &h.status, sizeof(s));
    if (load_acquire(&h.status_seq) == before) {
      *out = s;
      return st;
    }
    ++r->retries;
  }
  return PITSEG_READ_TORN;
}

std::uint64_t pitseg_reader_epoch(const pitseg_reader* r) {
  return r != nullptr && r->map.base != nullptr ? r->epoch : 0;
}
std::uint32_t pitseg_reader_max_points(const pitseg_reader* r) {
  return r != nullptr && r->map.base != nullptr ? r->map.header().max_points : 0;
}
std::uint64_t pitseg_reader_missed(const pitseg_reader* r) { return r != nullptr ? r->missed : 0; }
std::uint64_t pitseg_reader_retries(const pitseg_reader* r) { return r != nullptr ? r->retries : 0; }

const char* pitseg_read_status_name(pitseg_read_status s) {
  switch (s) {
    case PITSEG_READ_OK: return "OK";
    case PITSEG_READ_NO_NEW_FRAME: return "NO_NEW_FRAME";
    case PITSEG_READ_STALE: return "STALE";
    case PITSEG_READ_WRITER_RESTARTED: return "WRITER_RESTARTED";
    case PITSEG_READ_NOT_AVAILABLE: return "NOT_AVAILABLE";
    case PITSEG_READ_TORN: return "TORN";
    case PITSEG_READ_BAD_ARGUMENT: return "BAD_ARGUMENT";
  }
  return "?";
}

}  // extern "C"
