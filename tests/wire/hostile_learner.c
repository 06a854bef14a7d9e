/* A stranger on the learner's topics, written against idl/law_wire.idl alone
 * (no project code: C, Cyclone DDS, the idlc-generated types, zlib's CRC-32).
 * An actor's acks go in its partition actor-<id>, where it reads them.
 * It reads the run's control and weights off the wire, as anyone on the
 * network can, waits for iteration 1, and sends every actor one sample of each
 * kind an actor must refuse, one at a time:
 *
 *   control  a stop from another run; this run's control with supervision
 *            "nope", and with "law-2147483647"
 *   weights  this version's, every value NaN (then a control announcing them);
 *            another architecture's (then a control announcing them); 3x the
 *            size; the current blob replayed as the next version
 *   acks     for each actor: a watermark of 2^40 (beyond what it sent), and
 *            10^7 seqs above the watermark; then, to each, the bytes of XBE
 *            (an Ack encoded XCDR2 big-endian, over which Cyclone 0.10.2's
 *            deserialiser reads past its buffer) sent as they are
 *
 * and then the run's own control again. NAN and ARCH are weights files
 * (tests/actor/bad_weights.cc writes them).
 *
 * Usage: law-hostile-learner DOMAIN RUN ACTORS NAN ARCH XBE
 * Prints "sent KIND" per sample and exits 0, or 1 on an error.
 */
#include <dds/dds.h>
#include <dds/ddsi/ddsi_serdata.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <zlib.h>

#include "law_wire.h"

static dds_entity_t topic(dds_entity_t pp, const dds_topic_descriptor_t* desc, const char* run, const char* suffix) {
  char name[256];
  snprintf(name, sizeof name, "law/%s/%s", run, suffix);
  return dds_create_topic(pp, desc, name, NULL, NULL);
}

/* Reliable, transient-local, keep-last 1: the learner's control, weights and acks. */
static dds_qos_t* latest(void) {
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
  return q;
}

static char* read_file(const char* path, size_t* n) {
  FILE* f = fopen(path, "rb");
  if (!f) return NULL;
  fseek(f, 0, SEEK_END);
  *n = (size_t)ftell(f);
  fseek(f, 0, SEEK_SET);
  char* p = malloc(*n ? *n : 1);
  if (fread(p, 1, *n, f) != *n) {
    free(p);
    p = NULL;
  }
  fclose(f);
  return p;
}

/* Writes `n` bytes (encapsulation header and all) as a sample of the Ack
 * writer w, unchanged. The topic's sertype (Cyclone 0.10 has no getter) is that
 * of a sample written and taken serialized on a private topic of the type
 * (sertypes of one type are shared within a domain). The serdata is made from
 * a valid XCDR1 Ack of the same size and then overwritten: made from the bytes
 * themselves, Cyclone would normalise them here, and with the over-read input
 * corrupt this process's own heap. */
static const struct ddsi_sertype* ack_type(dds_entity_t pp) {
  static const struct ddsi_sertype* type = NULL; /* looked up once; the probe topic, which stays, keeps it */
  if (type) return type;
  dds_entity_t t = dds_create_topic(pp, &law_wire_Ack_desc, "law_hostile_probe", NULL, NULL);
  dds_qos_t* q = latest();
  dds_entity_t r = dds_create_reader(pp, t, q, NULL), pw = dds_create_writer(pp, t, q, NULL);
  dds_delete_qos(q);
  law_wire_Ack example;
  memset(&example, 0, sizeof example);
  if (t < 0 || r < 0 || pw < 0 || dds_write(pw, &example) < 0) return NULL;
  struct ddsi_serdata* probe = NULL;
  dds_sample_info_t info;
  for (int i = 0; i < 300 && dds_takecdr(r, &probe, 1, &info, DDS_ANY_STATE) != 1; ++i) dds_sleepfor(DDS_MSECS(10));
  if (!probe) return NULL;
  type = probe->type;
  ddsi_serdata_unref(probe);
  return type;
}

static int write_raw_ack(dds_entity_t pp, dds_entity_t w, const char* bytes, size_t n) {
  const struct ddsi_sertype* type = ack_type(pp);
  if (n < 44 || !type) return 0;
  /* XCDR1 LE: actor_id, pad, run_id, incarnation, watermark, length (all 0), 8-byte elements, then padding. */
  char* valid = calloc(n, 1);
  valid[1] = 1;
  const uint32_t elems = (uint32_t)((n - 44) / 8);
  memcpy(valid + 4 + 32, &elems, 4);
  ddsrt_iovec_t iov = {valid, (ddsrt_iov_len_t)n};
  struct ddsi_serdata* sd = ddsi_serdata_from_ser_iov(type, SDK_DATA, 1, &iov, n);
  free(valid);
  if (sd == NULL) return 0;
  ddsrt_iovec_t ref;
  struct ddsi_serdata* held = ddsi_serdata_to_ser_ref(sd, 0, n, &ref);
  memcpy(ref.iov_base, bytes, n);
  ddsi_serdata_to_ser_unref(held, &ref);
  return dds_writecdr(w, sd) >= 0; /* the write owns sd */
}

static uint32_t crc(const void* p, size_t n) { return (uint32_t)crc32(0L, (const Bytef*)p, (uInt)n); }

/* Takes into `sample` (its contents allocated by DDS, the caller's) until
 * `ok(sample)` holds, within `secs`. */
static int take_until(dds_entity_t reader, void* sample, int (*ok)(const void*), int secs) {
  for (int i = 0; i < secs * 20; ++i) {
    void* buf[1] = {sample};
    dds_sample_info_t info;
    while (dds_take(reader, buf, &info, 1, 1) > 0)
      if (info.valid_data && ok(sample)) return 1;
    dds_sleepfor(DDS_MSECS(50));
  }
  return 0;
}

static int iteration_1(const void* p) {
  const law_wire_Control* c = p;
  return c->iteration >= 1 && c->phase == 0 && c->policy_version >= 1;
}
static uint64_t want_version;
static int that_version(const void* p) { return ((const law_wire_Weights*)p)->version == want_version; }

static int wait_matched(dds_entity_t w) {
  for (int i = 0; i < 200; ++i) {
    dds_publication_matched_status_t st;
    if (dds_get_publication_matched_status(w, &st) == 0 && st.current_count > 0) return 1;
    dds_sleepfor(DDS_MSECS(50));
  }
  return 0;
}

static dds_entity_t cw, ww;
#define MAX_ACTORS 16
static dds_entity_t aw[MAX_ACTORS]; /* one ack writer per actor, in its partition actor-<id> */

static int send_control(const law_wire_Control* c, const char* kind) {
  if (dds_write(cw, c) < 0) return fprintf(stderr, "write control %s\n", kind), 0;
  printf("sent control %s\n", kind);
  fflush(stdout);
  dds_sleepfor(DDS_MSECS(700)); /* one at a time: each actor takes (and refuses) it first */
  return 1;
}

static int send_weights(const law_wire_Weights* real, uint64_t version, const char* bytes, size_t n,
                        const char* kind) {
  law_wire_Weights w = *real;
  w.version = version;
  w.state._buffer = (uint8_t*)bytes;
  w.state._length = w.state._maximum = (uint32_t)n;
  w.state._release = false;
  w.state_crc = crc(bytes, n);
  if (dds_write(ww, &w) < 0) return fprintf(stderr, "write weights %s\n", kind), 0;
  printf("sent weights %s\n", kind);
  fflush(stdout);
  dds_sleepfor(DDS_MSECS(700));
  return 1;
}

int main(int argc, char** argv) {
  if (argc != 7) {
    fprintf(stderr, "usage: %s DOMAIN RUN ACTORS NAN ARCH XBE\n", argv[0]);
    return 2;
  }
  const dds_domainid_t domain = (dds_domainid_t)atoi(argv[1]);
  const char* run = argv[2];
  const int actors = atoi(argv[3]);
  size_t nan_n = 0, arch_n = 0, xbe_n = 0;
  char* nan_w = read_file(argv[4], &nan_n);
  char* arch_w = read_file(argv[5], &arch_n);
  char* xbe = read_file(argv[6], &xbe_n);
  if (!nan_w || !arch_w || !xbe) return fprintf(stderr, "cannot read %s, %s or %s\n", argv[4], argv[5], argv[6]), 1;

  dds_entity_t pp = dds_create_participant(domain, NULL, NULL);
  if (pp < 0) return fprintf(stderr, "participant: %s\n", dds_strretcode(pp)), 1;
  dds_entity_t ct = topic(pp, &law_wire_Control_desc, run, "control");
  dds_entity_t wt = topic(pp, &law_wire_Weights_desc, run, "weights");
  dds_entity_t at = topic(pp, &law_wire_Ack_desc, run, "acks");
  dds_qos_t* q = latest();
  dds_entity_t cr = dds_create_reader(pp, ct, q, NULL), wr = dds_create_reader(pp, wt, q, NULL);
  cw = dds_create_writer(pp, ct, q, NULL);
  ww = dds_create_writer(pp, wt, q, NULL);
  if (actors < 1 || actors > MAX_ACTORS) return fprintf(stderr, "ACTORS must be 1..%d\n", MAX_ACTORS), 2;
  for (int a = 0; a < actors; ++a) {
    char part[32];
    snprintf(part, sizeof part, "actor-%d", a);
    dds_qos_t* qa = latest();
    dds_qset_partition1(qa, part);
    aw[a] = dds_create_writer(pp, at, qa, NULL);
    dds_delete_qos(qa);
    if (aw[a] < 0) return fprintf(stderr, "ack writer %s\n", part), 1;
  }
  dds_delete_qos(q);
  if (cr < 0 || wr < 0 || cw < 0 || ww < 0) return fprintf(stderr, "readers or writers\n"), 1;

  /* What anyone on the network reads: the run's control and its weights. */
  law_wire_Control real;
  memset(&real, 0, sizeof real);
  if (!take_until(cr, &real, iteration_1, 300)) return fprintf(stderr, "no control of iteration 1\n"), 1;
  law_wire_Weights weights;
  memset(&weights, 0, sizeof weights);
  want_version = real.policy_version;
  if (!take_until(wr, &weights, that_version, 60))
    return fprintf(stderr, "no weights of version %llu\n", (unsigned long long)want_version), 1;
  printf("read control of run %016llx iteration %u, weights %llu (%u bytes)\n", (unsigned long long)real.run_id,
         real.iteration, (unsigned long long)weights.version, weights.state._length);
  if (!wait_matched(cw) || !wait_matched(ww)) return fprintf(stderr, "no actor matched\n"), 1;
  for (int a = 0; a < actors; ++a)
    if (!wait_matched(aw[a])) return fprintf(stderr, "actor %d's ack reader did not match\n", a), 1;

  law_wire_Control c = real;
  c.run_id ^= 0x5a5a5a5a5a5a5a5aull;
  c.learner_incarnation ^= 0x1234567ull;
  c.phase = 2;
  if (!send_control(&c, "stop-of-another-run")) return 1;
  c = real;
  c.supervision = "nope";
  if (!send_control(&c, "supervision-nope")) return 1;
  c.supervision = "law-2147483647";
  if (!send_control(&c, "supervision-law-2147483647")) return 1;

  /* Weights announced by a control of this run first (weights of the announced
   * version with another CRC are refused as a forgery at once). */
  c = real;
  c.policy_crc = crc(nan_w, nan_n);
  if (!send_control(&c, "announcing-nan")) return 1;
  if (!send_weights(&weights, weights.version, nan_w, nan_n, "nan")) return 1;
  c.policy_crc = crc(arch_w, arch_n);
  if (!send_control(&c, "announcing-other-architecture")) return 1;
  if (!send_weights(&weights, weights.version, arch_w, arch_n, "other-architecture")) return 1;
  if (!send_control(&real, "the-run's-own")) return 1;
  const size_t big_n = (size_t)weights.state._length * 3;
  char* big = calloc(big_n, 1);
  if (!send_weights(&weights, weights.version + 7, big, big_n, "oversized")) return 1;
  free(big);
  if (!send_weights(&weights, weights.version + 1, (const char*)weights.state._buffer, weights.state._length,
                    "replayed-as-next-version"))
    return 1;

  /* Acks in the learner's name. */
  const uint32_t n_above = 10000000;
  uint64_t* above = malloc(sizeof(uint64_t) * n_above);
  for (uint32_t i = 0; i < n_above; ++i) above[i] = 1 + (uint64_t)i;
  for (int a = 0; a < actors; ++a) {
    law_wire_Ack k;
    memset(&k, 0, sizeof k);
    k.actor_id = (uint32_t)a;
    k.run_id = real.run_id;
    k.learner_incarnation = real.learner_incarnation;
    k.watermark = 1ull << 40;
    if (dds_write(aw[a], &k) < 0) return fprintf(stderr, "write ack\n"), 1;
    printf("sent ack beyond-sent actor %d\n", a);
    fflush(stdout);
    dds_sleepfor(DDS_MSECS(700));
    k.watermark = 0;
    k.above._buffer = above;
    k.above._length = k.above._maximum = n_above;
    k.above._release = false;
    if (dds_write(aw[a], &k) < 0) return fprintf(stderr, "write ack\n"), 1;
    printf("sent ack 10^7-above actor %d\n", a);
    fflush(stdout);
    dds_sleepfor(DDS_MSECS(1500));
  }
  free(above);
  for (int a = 0; a < actors; ++a)
    if (!write_raw_ack(pp, aw[a], xbe, xbe_n)) return fprintf(stderr, "write raw ack\n"), 1;
  printf("sent ack xcdr2-big-endian\n");
  fflush(stdout);
  dds_sleepfor(DDS_SECS(2)); /* let reliable delivery complete */
  dds_delete(pp);
  return 0;
}
