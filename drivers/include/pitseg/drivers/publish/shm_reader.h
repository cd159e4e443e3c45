/* pitseg shared-memory reader: the C ABI (libpitseg_reader). Attaches read-only to the
 * segment pitsegd writes (publish/wire.h), copies the newest frame out of its seqlock slot and
 * tells the caller whether the writer is alive (OK), silent (STALE) or was replaced
 * (WRITER_RESTARTED). A reader never writes to the segment and can never block the writer.
 *
 * Thread-safety: one pitseg_reader per thread; several readers (threads or processes) may attach
 * to one segment. No call allocates except pitseg_reader_open() and re-attaching after a restart. */
#ifndef PITSEG_DRIVERS_PUBLISH_SHM_READER_H
#define PITSEG_DRIVERS_PUBLISH_SHM_READER_H

#include <stdint.h>

#include "pitseg/drivers/publish/wire.h"

#if defined(__GNUC__)
#define PITSEG_READER_API __attribute__((visibility("default")))
#else
#define PITSEG_READER_API
#endif

#ifdef __cplusplus
extern "C" {
#endif

typedef enum pitseg_read_status {
  PITSEG_READ_OK = 0,               /* a new frame was copied */
  PITSEG_READ_NO_NEW_FRAME = 1,     /* the writer is alive; nothing newer than the last frame read */
  PITSEG_READ_STALE = 2,            /* the heartbeat is older than stale_after_ns, or the writer
                                       stopped (after a clean stop, frames not read yet are still
                                       handed out first) */
  PITSEG_READ_WRITER_RESTARTED = 3, /* a new writer (new epoch) replaced the one attached to: now
                                       attached to the new one; read again */
  PITSEG_READ_NOT_AVAILABLE = 4,    /* no segment of that name (yet), or not a pitseg segment */
  PITSEG_READ_TORN = 5,             /* the writer lapped every attempt (reader far too slow) */
  PITSEG_READ_BAD_ARGUMENT = 6      /* null reader or output buffers too small */
} pitseg_read_status;

/* Where a read puts a frame. Any array pointer may be NULL (not copied); capacity is the element
 * count of every non-NULL array. meta is always filled on OK. */
typedef struct pitseg_frame_buffers {
  pitseg_slot_meta meta;
  uint8_t* labels;
  float* x;
  float* y;
  float* z;
  uint8_t* intensity;
  int32_t* time_us;
  uint32_t capacity;
} pitseg_frame_buffers;

typedef struct pitseg_reader pitseg_reader;

/* name: the shm_open name ("/pitseg"); stale_after_ns: heartbeat age that counts as STALE
 * (<= 0: 500 ms). Returns NULL only when out of memory or name is NULL; a segment that does not
 * exist yet is not an error (reads say NOT_AVAILABLE until it appears). */
PITSEG_READER_API pitseg_reader* pitseg_reader_open(const char* name, int64_t stale_after_ns);
PITSEG_READER_API void pitseg_reader_close(pitseg_reader* reader);

/* Attaches if not attached yet: OK when attached, WRITER_RESTARTED when the segment found is a
 * new writer's, NOT_AVAILABLE otherwise (look-ups by name are rate-limited to 10 per second).
 * Reads attach on their own; this lets a caller size its buffers from
 * pitseg_reader_max_points() first. */
PITSEG_READER_API pitseg_read_status pitseg_reader_attach(pitseg_reader* reader);
/* Copies the newest frame if it is newer than the last one this reader returned. */
PITSEG_READER_API pitseg_read_status pitseg_reader_read_latest(pitseg_reader* reader, pitseg_frame_buffers* out);
/* Copies the daemon's status block (OK, STALE, WRITER_RESTARTED or NOT_AVAILABLE; the block is
 * filled on OK and STALE). */
PITSEG_READER_API pitseg_read_status pitseg_reader_read_status(pitseg_reader* reader, pitseg_status* out);

/* The attached segment's writer epoch (0 when not attached) and layout. */
PITSEG_READER_API uint64_t pitseg_reader_epoch(const pitseg_reader* reader);
PITSEG_READER_API uint32_t pitseg_reader_max_points(const pitseg_reader* reader);
/* Frames skipped by this reader: frames written since its previous OK that it never saw. */
PITSEG_READER_API uint64_t pitseg_reader_missed(const pitseg_reader* reader);
/* Torn copies retried (the writer was inside the slot). */
PITSEG_READER_API uint64_t pitseg_reader_retries(const pitseg_reader* reader);

PITSEG_READER_API const char* pitseg_read_status_name(pitseg_read_status status);

#ifdef __cplusplus
}
#endif

#endif /* PITSEG_DRIVERS_PUBLISH_SHM_READER_H */
