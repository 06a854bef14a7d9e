/* A hostile participant, written against idl/law_wire.idl and
 * idl/law_records.proto alone (no project code: C, Cyclone DDS and the
 * idlc-generated types; records hand-encoded in protobuf's wire format).
 * It joins a run as actor ACTOR (publishing in that actor's partition, as an
 * actor's identity may) and sends one sample of every kind the learner must
 * refuse, each built to pass every check before the one it breaks:
 *
 *   trajectories  0 steps; max_steps + 2 steps; a token 2^30; progress 3e38;
 *                 progress -0.5; an oracle action 7; invalid UTF-8 in the
 *                 episode id, the scene id and the oracle name; 600 tokens;
 *                 image bytes that do not fit the sizes
 *   actor status  wire version 99; steps/s NaN; state 42
 *   eval results  split "\xff..."; SR NaN; TL 1e300
 *
 * Usage: law-hostile-peer DOMAIN RUN ACTOR RUN_ID_HEX EPISODE SCENE SIZE MAX_STEPS
 * Prints one line per sample sent ("sent KIND") and exits 0, or 1 on a DDS error.
 */
#include <dds/dds.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "law_wire.h"

/* ---- protobuf wire format (proto3), just what a trajectory record needs ---- */
typedef struct {
  uint8_t* p;
  size_t n, cap;
} buf;

static void put(buf* b, const void* d, size_t n) {
  if (b->n + n > b->cap) {
    b->cap = (b->n + n) * 2 + 64;
    b->p = realloc(b->p, b->cap);
  }
  memcpy(b->p + b->n, d, n);
  b->n += n;
}
static void varint(buf* b, uint64_t v) {
  uint8_t x;
  do {
    x = v & 0x7f;
    v >>= 7;
    if (v) x |= 0x80;
    put(b, &x, 1);
  } while (v);
}
static void tag(buf* b, int field, int type) { varint(b, ((uint64_t)field << 3) | (uint64_t)type); }
static void int_field(buf* b, int field, int64_t v) { /* int32/int64/uint: negatives as 10-byte varints */
  tag(b, field, 0);
  varint(b, (uint64_t)v);
}
static void float_field(buf* b, int field, float f) {
  tag(b, field, 5);
  put(b, &f, 4); /* little-endian host */
}
static void bytes_field(buf* b, int field, const void* d, size_t n) {
  tag(b, field, 2);
  varint(b, n);
  put(b, d, n);
}
static void msg_field(buf* b, int field, const buf* m) { bytes_field(b, field, m->p, m->n); }

typedef struct {
  const char *episode, *scene, *oracle;
  int steps, tokens, size, bad_token_at, oracle_action, rgb_bytes;
  float progress;
  uint32_t actor;
  uint64_t run_id, seq;
} record_spec;

static buf record(const record_spec* r) {
  buf b = {0};
  bytes_field(&b, 1, r->episode, strlen(r->episode));
  bytes_field(&b, 2, r->scene, strlen(r->scene));
  buf toks = {0};
  for (int i = 0; i < r->tokens; ++i) varint(&toks, (uint64_t)(i == r->bad_token_at ? (1 << 30) : 5 + i % 20));
  bytes_field(&b, 3, toks.p, toks.n); /* packed repeated int32 */
  int_field(&b, 4, r->size);
  int_field(&b, 5, r->size);
  const size_t depth_n = (size_t)r->size * r->size * 2, rgb_n = r->rgb_bytes ? (size_t)r->rgb_bytes : depth_n / 2 * 3;
  uint8_t* zeros = calloc(depth_n + rgb_n, 1);
  for (int s = 0; s < r->steps; ++s) {
    buf step = {0}, pose = {0};
    bytes_field(&step, 1, zeros, depth_n);
    bytes_field(&step, 2, zeros, rgb_n);
    int_field(&step, 3, s == 0 ? -1 : 1);
    int_field(&step, 4, s == 1 ? r->oracle_action : 1);
    int_field(&step, 5, 1);
    float_field(&pose, 7, 1.0f); /* qw */
    msg_field(&step, 6, &pose);
    float_field(&step, 7, s == 1 ? r->progress : 0.1f);
    int_field(&step, 8, -1);
    msg_field(&b, 6, &step);
    free(step.p);
    free(pose.p);
  }
  free(zeros);
  buf outcome = {0};
  int_field(&outcome, 4, r->steps);
  msg_field(&b, 7, &outcome);
  float_field(&b, 9, 1.0f); /* beta */
  int_field(&b, 10, r->actor);
  int_field(&b, 11, (int64_t)r->run_id);
  int_field(&b, 12, (int64_t)r->seq);
  bytes_field(&b, 13, r->oracle, strlen(r->oracle));
  int_field(&b, 15, 1); /* schema version */
  free(toks.p);
  free(outcome.p);
  return b;
}

static dds_entity_t writer(dds_entity_t pp, const dds_topic_descriptor_t* desc, const char* run, const char* suffix,
                           const char* partition, int reliable) {
  char name[256];
  snprintf(name, sizeof name, "law/%s/%s", run, suffix);
  dds_entity_t topic = dds_create_topic(pp, desc, name, NULL, NULL);
  if (topic < 0) return topic;
  dds_qos_t* q = dds_create_qos();
  if (reliable) {
    dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
    dds_qset_history(q, DDS_HISTORY_KEEP_ALL, 0);
  } else {
    dds_qset_reliability(q, DDS_RELIABILITY_BEST_EFFORT, 0);
  }
  if (strcmp(suffix, "eval_results") == 0) {
    dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
    dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 16);
  }
  if (partition) dds_qset_partition1(q, partition);
  dds_entity_t w = dds_create_writer(pp, topic, q, NULL);
  dds_delete_qos(q);
  return w;
}

static int matched(dds_entity_t w) {
  dds_publication_matched_status_t st;
  return dds_get_publication_matched_status(w, &st) == 0 ? (int)st.current_count : 0;
}

static int wait_matched(dds_entity_t w) {
  for (int i = 0; i < 200 && matched(w) == 0; ++i) dds_sleepfor(DDS_MSECS(50));
  return matched(w) > 0;
}

int main(int argc, char** argv) {
  if (argc != 9) {
    fprintf(stderr, "usage: %s DOMAIN RUN ACTOR RUN_ID_HEX EPISODE SCENE SIZE MAX_STEPS\n", argv[0]);
    return 2;
  }
  const dds_domainid_t domain = (dds_domainid_t)atoi(argv[1]);
  const char* run = argv[2];
  const uint32_t actor = (uint32_t)strtoul(argv[3], NULL, 10);
  const uint64_t run_id = strtoull(argv[4], NULL, 16);
  const char *episode = argv[5], *scene = argv[6];
  const int size = atoi(argv[7]), max_steps = atoi(argv[8]);
  char partition[32];
  snprintf(partition, sizeof partition, "actor-%u", actor);

  dds_entity_t pp = dds_create_participant(domain, NULL, NULL);
  if (pp < 0) return fprintf(stderr, "participant: %s\n", dds_strretcode(pp)), 1;
  dds_entity_t tw = writer(pp, &law_wire_Trajectory_desc, run, "trajectories", partition, 1);
  dds_entity_t sw = writer(pp, &law_wire_ActorStatus_desc, run, "actor_status", partition, 0);
  dds_entity_t ew = writer(pp, &law_wire_EvalResult_desc, run, "eval_results", partition, 1);
  if (tw < 0 || sw < 0 || ew < 0) return fprintf(stderr, "writers: %d %d %d\n", tw, sw, ew), 1;
  if (!wait_matched(tw) || !wait_matched(ew)) return fprintf(stderr, "no learner matched on run %s\n", run), 1;

  const record_spec good = {episode, scene, "law-pano", 3, 10, size, -1, 1, 0, 0.5f, actor, run_id, 0};
  struct {
    const char* kind;
    record_spec r;
  } cases[11];
  int n = 0;
  for (int k = 0; k < 11; ++k) cases[k].r = good;
  cases[n].kind = "zero-steps";
  cases[n++].r.steps = 0;
  cases[n].kind = "too-many-steps";
  cases[n++].r.steps = max_steps + 2;
  cases[n].kind = "token-out-of-range";
  cases[n++].r.bad_token_at = 3;
  cases[n].kind = "too-many-tokens";
  cases[n++].r.tokens = 600;
  cases[n].kind = "huge-progress";
  cases[n++].r.progress = 3e38f;
  cases[n].kind = "negative-progress";
  cases[n++].r.progress = -0.5f;
  cases[n].kind = "action-7";
  cases[n++].r.oracle_action = 7;
  cases[n].kind = "image-bytes";
  cases[n++].r.rgb_bytes = 5;
  cases[n].kind = "utf8-episode-id";
  cases[n++].r.episode = "ep\xff\xfe";
  cases[n].kind = "utf8-scene-id";
  cases[n++].r.scene = "\xc3(";
  cases[n].kind = "utf8-oracle";
  cases[n++].r.oracle = "law-\xed\xa0\x80";
  for (int k = 0; k < n; ++k) {
    cases[k].r.seq = 1000 + (uint64_t)k;
    buf rec = record(&cases[k].r);
    law_wire_Trajectory t;
    memset(&t, 0, sizeof t);
    t.actor_id = actor;
    t.run_id = run_id;
    t.seq = cases[k].r.seq;
    t.record._buffer = rec.p;
    t.record._length = t.record._maximum = (uint32_t)rec.n;
    t.record._release = false;
    dds_return_t rc = dds_write(tw, &t);
    free(rec.p);
    if (rc < 0) return fprintf(stderr, "write %s: %s\n", cases[k].kind, dds_strretcode(rc)), 1;
    printf("sent trajectory %s\n", cases[k].kind);
  }

  law_wire_ActorStatus s;
  memset(&s, 0, sizeof s);
  s.actor_id = actor;
  s.run_id = run_id;
  s.incarnation = 77;
  s.wire_version = 99;
  dds_write(sw, &s);
  printf("sent status wire-version-99\n");
  dds_sleepfor(DDS_MSECS(500)); /* keep-last 1 per actor at the reader: one at a time */
  s.wire_version = 2; /* this build's (common/wire/protocol.h kWireVersion) */
  s.steps_per_s = NAN;
  dds_write(sw, &s);
  printf("sent status nan-steps\n");
  dds_sleepfor(DDS_MSECS(500));
  s.steps_per_s = 1;
  s.state = 42;
  dds_write(sw, &s);
  printf("sent status state-42\n");

  law_wire_EvalResult e;
  memset(&e, 0, sizeof e);
  e.actor_id = actor;
  e.run_id = run_id;
  e.episodes = 10;
  e.sr = e.os = e.spl = e.ndtw = e.sdtw = e.wa = 0.1;
  e.tl = e.ne = 5;
  e.policy_version = 0;
  e.split = "\xffval";
  dds_write(ew, &e);
  printf("sent eval utf8-split\n");
  e.split = "val_seen";
  e.policy_version = 0;
  e.sr = NAN;
  e.actor_id = actor;
  dds_write(ew, &e);
  printf("sent eval nan-sr\n");
  e.sr = 0.1;
  e.tl = 1e300;
  dds_write(ew, &e);
  printf("sent eval huge-tl\n");
  fflush(stdout);
  dds_sleepfor(DDS_SECS(2)); /* let reliable delivery complete */
  dds_delete(pp);
  return 0;
}
