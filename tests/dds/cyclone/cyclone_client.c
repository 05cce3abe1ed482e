/* A worker written only against Eclipse Cyclone DDS (C, types from idlc on idl/): what a third-party client of the
 * ans wire contract does (docs/DDS.md "Wire contract"). It waits for a server's status, joins it (addressed, the
 * JOIN re-sent every 250 ms until answered, as the contract says), resets its envs once (no re-send: the first
 * answer must arrive) and steps them, checking every batch; then says goodbye.
 *
 *   cyclone_client DOMAIN [ENVS=4] [STEPS=50]
 *
 * Prints one line "cyclone client: join->assign MS ms, first reset MS ms, STEPS steps x ENVS envs ok" and exits 0;
 * on failure one line "cyclone client: error: ..." and exits 1. */
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "control.h"
#include "dds/dds.h"
#include "step.h"

static void fail(const char* what) {
  printf("cyclone client: error: %s\n", what);
  fflush(stdout);
  exit(1);
}

static double now_ms(void) { return (double)dds_time() / 1e6; }

static dds_qos_t* reliable(int32_t depth) {
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, depth);
  return q;
}

/* Takes one sample into `sample` (a struct of the reader's type); 1 when one was valid. */
static int take_one(dds_entity_t reader, void* sample) {
  void* samples[1] = {sample};
  dds_sample_info_t info;
  const dds_return_t n = dds_take(reader, samples, &info, 1, 1);
  return n > 0 && info.valid_data;
}

int main(int argc, char** argv) {
  if (argc < 2) fail("usage: cyclone_client DOMAIN [ENVS] [STEPS]");
  const dds_domainid_t domain = (dds_domainid_t)atoi(argv[1]);
  const uint32_t envs = argc > 2 ? (uint32_t)atoi(argv[2]) : 4;
  const int steps = argc > 3 ? atoi(argv[3]) : 50;
  if (envs < 1 || envs > 16 || steps < 1) fail("ENVS must be 1..16 and STEPS >= 1");

  const dds_entity_t pp = dds_create_participant(domain, NULL, NULL);
  if (pp < 0) fail("cannot create the participant");
  /* The worker id the server sees: our participant's GUID prefix, 24 hex digits. */
  dds_guid_t guid;
  if (dds_get_guid(pp, &guid) != DDS_RETCODE_OK) fail("no participant GUID");
  char me[25];
  for (int i = 0; i < 12; ++i) snprintf(me + 2 * i, 3, "%02x", guid.v[i]);
  char obs_topic[64];
  snprintf(obs_topic, sizeof obs_topic, "ans_observation_%s", me);

  const dds_entity_t t_control = dds_create_topic(pp, &ans_msg_EpisodeControl_desc, "ans_control", NULL, NULL);
  const dds_entity_t t_assign = dds_create_topic(pp, &ans_msg_EpisodeControl_desc, "ans_assignment", NULL, NULL);
  const dds_entity_t t_error = dds_create_topic(pp, &ans_msg_ErrorReply_desc, "ans_error", NULL, NULL);
  const dds_entity_t t_status = dds_create_topic(pp, &ans_msg_ServerStatus_desc, "ans_status", NULL, NULL);
  const dds_entity_t t_request = dds_create_topic(pp, &ans_msg_StepRequest_desc, "ans_step_request", NULL, NULL);
  const dds_entity_t t_obs = dds_create_topic(pp, &ans_msg_ObservationBatch_desc, obs_topic, NULL, NULL);
  if (t_control < 0 || t_assign < 0 || t_error < 0 || t_status < 0 || t_request < 0 || t_obs < 0)
    fail("cannot create the topics");

  /* QoS the server's endpoints accept (docs/DDS.md): its control reader asks for an AUTOMATIC liveliness lease of
   * 1 s, so our control writer must offer at most that. */
  dds_qos_t* q_control = reliable(64);
  dds_qset_liveliness(q_control, DDS_LIVELINESS_AUTOMATIC, DDS_SECS(1));
  const dds_entity_t w_control = dds_create_writer(pp, t_control, q_control, NULL);
  dds_qos_t* q_request = reliable(8);
  const dds_entity_t w_request = dds_create_writer(pp, t_request, q_request, NULL);
  dds_qos_t* q_answers = reliable(64);
  const dds_entity_t r_assign = dds_create_reader(pp, t_assign, q_answers, NULL);
  const dds_entity_t r_error = dds_create_reader(pp, t_error, q_answers, NULL);
  dds_qos_t* q_status = reliable(1);
  dds_qset_durability(q_status, DDS_DURABILITY_TRANSIENT_LOCAL);
  const dds_entity_t r_status = dds_create_reader(pp, t_status, q_status, NULL);
  dds_qos_t* q_obs = reliable(1);
  const dds_entity_t r_obs = dds_create_reader(pp, t_obs, q_obs, NULL);
  if (w_control < 0 || w_request < 0 || r_assign < 0 || r_error < 0 || r_status < 0 || r_obs < 0)
    fail("cannot create the endpoints");

  /* A server's status (TRANSIENT_LOCAL: the last one comes on matching). */
  ans_msg_ServerStatus status;
  memset(&status, 0, sizeof status);
  char server[65] = "";
  for (double t0 = now_ms(); server[0] == '\0'; dds_sleepfor(DDS_MSECS(20))) {
    if (take_one(r_status, &status)) {
      if (!status.draining && status.envs_free >= envs) snprintf(server, sizeof server, "%s", status.server);
      ans_msg_ServerStatus_free(&status, DDS_FREE_CONTENTS);
      memset(&status, 0, sizeof status);
    }
    if (now_ms() - t0 > 20000) fail("no server with enough free environments published its status in 20 s");
  }
  /* Our control writer and the server's answer writers must have matched before we ask. */
  for (double t0 = now_ms();; dds_sleepfor(DDS_MSECS(10))) {
    dds_publication_matched_status_t pm;
    dds_subscription_matched_status_t sm;
    dds_get_publication_matched_status(w_control, &pm);
    dds_get_subscription_matched_status(r_assign, &sm);
    if (pm.current_count > 0 && sm.current_count > 0) break;
    if (now_ms() - t0 > 10000) fail("the server's control reader / assignment writer did not match in 10 s");
  }

  /* JOIN, addressed; re-sent every 250 ms until the ASSIGN comes (our first may reach the server's reader before it
   * knows our writer). */
  ans_msg_EpisodeControl join;
  memset(&join, 0, sizeof join);
  snprintf(join.worker, sizeof join.worker, "%s", me);
  snprintf(join.server, sizeof join.server, "%s", server);
  join.request_id = 1;
  join.kind = ans_msg_CONTROL_JOIN;
  join.count = envs;
  uint32_t ids[16];
  uint32_t n_ids = 0;
  const double join_t0 = now_ms();
  double last_send = -1e9;
  ans_msg_EpisodeControl answer;
  memset(&answer, 0, sizeof answer);
  while (n_ids == 0) {
    if (now_ms() - last_send >= 250) {
      if (dds_write(w_control, &join) != DDS_RETCODE_OK) fail("the JOIN could not be written");
      last_send = now_ms();
    }
    while (take_one(r_assign, &answer)) {
      if (strcmp(answer.worker, me) == 0 && answer.request_id == 1 && answer.kind == ans_msg_CONTROL_ASSIGN) {
        for (uint32_t i = 0; i < answer.env_ids._length && i < 16; ++i) ids[n_ids++] = answer.env_ids._buffer[i];
      }
      ans_msg_EpisodeControl_free(&answer, DDS_FREE_CONTENTS);
      memset(&answer, 0, sizeof answer);
    }
    ans_msg_ErrorReply err;
    memset(&err, 0, sizeof err);
    while (take_one(r_error, &err)) {
      if (strcmp(err.worker, me) == 0 && err.request_id == 1) {
        char what[400];
        snprintf(what, sizeof what, "join refused: %s", err.reason);
        fail(what);
      }
      ans_msg_ErrorReply_free(&err, DDS_FREE_CONTENTS);
      memset(&err, 0, sizeof err);
    }
    if (now_ms() - join_t0 > 10000) fail("no ASSIGN within 10 s");
    dds_sleepfor(DDS_MSECS(2));
  }
  const double join_ms = now_ms() - join_t0;
  if (n_ids != envs) fail("the ASSIGN has another number of environments than asked");
  /* The server answered once its observation writer for us matched our reader. */
  for (double t0 = now_ms();; dds_sleepfor(DDS_MSECS(5))) {
    dds_subscription_matched_status_t sm;
    dds_get_subscription_matched_status(r_obs, &sm);
    if (sm.current_count > 0) break;
    if (now_ms() - t0 > 5000) fail("the server's observation writer for us did not match in 5 s");
  }

  ans_msg_ObservationBatch* batch = ans_msg_ObservationBatch__alloc();
  /* Waits for the batch answering `rid` (an error reply fails). Returns its arrival time. */
#define AWAIT_BATCH(rid, what)                                                                               \
  do {                                                                                                       \
    const double t0_ = now_ms();                                                                             \
    int got_ = 0;                                                                                            \
    while (!got_) {                                                                                          \
      void* s_[1] = {batch};                                                                                 \
      dds_sample_info_t info_;                                                                               \
      while (dds_take(r_obs, s_, &info_, 1, 1) > 0) {                                                        \
        if (info_.valid_data && strcmp(batch->worker, me) == 0 && batch->request_id == (rid)) {              \
          got_ = 1;                                                                                          \
          break;                                                                                             \
        }                                                                                                    \
      }                                                                                                      \
      ans_msg_ErrorReply e_;                                                                                 \
      memset(&e_, 0, sizeof e_);                                                                             \
      while (take_one(r_error, &e_)) {                                                                       \
        if (strcmp(e_.worker, me) == 0 && e_.request_id == (rid)) {                                          \
          char w_[400];                                                                                      \
          snprintf(w_, sizeof w_, "%s refused: %s", what, e_.reason);                                        \
          fail(w_);                                                                                          \
        }                                                                                                    \
      }                                                                                                      \
      if (!got_ && now_ms() - t0_ > 5000) fail("no answer to the " what " within 5 s");                    \
      if (!got_) dds_sleepfor(DDS_MSECS(1));                                                                 \
    }                                                                                                        \
  } while (0)

  /* RESET, once: the first answer must arrive (the server primes a new observation writer before the ASSIGN). */
  ans_msg_EpisodeControl reset;
  memset(&reset, 0, sizeof reset);
  snprintf(reset.worker, sizeof reset.worker, "%s", me);
  snprintf(reset.server, sizeof reset.server, "%s", server);
  reset.request_id = 2;
  reset.kind = ans_msg_CONTROL_RESET;
  reset.env_ids._buffer = ids;
  reset.env_ids._length = reset.env_ids._maximum = n_ids;
  reset.episode_id = 7;
  const double reset_t0 = now_ms();
  if (dds_write(w_control, &reset) != DDS_RETCODE_OK) fail("the RESET could not be written");
  AWAIT_BATCH(2, "first reset");
  const double reset_ms = now_ms() - reset_t0;
  if (batch->envs._length != n_ids) fail("the reset's batch has another number of environments");
  for (uint32_t i = 0; i < n_ids; ++i) {
    const ans_msg_EnvObservation* o = &batch->envs._buffer[i];
    if (o->env_id != ids[i] || !o->reset || o->step != 0) fail("the reset's batch is not the reset of our envs");
  }

  uint8_t actions[16];
  ans_msg_StepRequest req;
  memset(&req, 0, sizeof req);
  snprintf(req.worker, sizeof req.worker, "%s", me);
  snprintf(req.server, sizeof req.server, "%s", server);
  req.env_ids._buffer = ids;
  req.env_ids._length = req.env_ids._maximum = n_ids;
  req.actions._buffer = actions;
  req.actions._length = req.actions._maximum = n_ids;
  for (int s = 1; s <= steps; ++s) {
    for (uint32_t i = 0; i < n_ids; ++i) actions[i] = (uint8_t)((s + i) % 3);
    req.request_id = (uint64_t)(2 + s);
    req.seq = (uint64_t)s;
    if (dds_write(w_request, &req) != DDS_RETCODE_OK) fail("a step request could not be written");
    AWAIT_BATCH(req.request_id, "step");
    if (batch->envs._length != n_ids) fail("a step's batch has another number of environments");
    for (uint32_t i = 0; i < n_ids; ++i) {
      const ans_msg_EnvObservation* o = &batch->envs._buffer[i];
      int seen = 0;
      for (int p = 0; p < 16384; ++p) seen |= o->depth_mm[p] != 0;
      if (o->env_id != ids[i] || o->step != (uint32_t)s || o->episode_id != 7 || !seen)
        fail("a step's observation is not the next step of our env (id, step, episode or empty depth)");
    }
  }

  ans_msg_EpisodeControl bye;
  memset(&bye, 0, sizeof bye);
  snprintf(bye.worker, sizeof bye.worker, "%s", me);
  snprintf(bye.server, sizeof bye.server, "%s", server);
  bye.request_id = (uint64_t)(3 + steps);
  bye.kind = ans_msg_CONTROL_GOODBYE;
  dds_write(w_control, &bye);
  dds_sleepfor(DDS_MSECS(200));
  printf("cyclone client: join->assign %.1f ms, first reset %.1f ms, %d steps x %u envs ok (server %s)\n", join_ms,
         reset_ms, steps, n_ids, server);
  fflush(stdout);
  ans_msg_ObservationBatch_free(batch, DDS_FREE_ALL);
  dds_delete_qos(q_control);
  dds_delete_qos(q_request);
  dds_delete_qos(q_answers);
  dds_delete_qos(q_status);
  dds_delete_qos(q_obs);
  dds_delete(pp);
  return 0;
}
