/* A ROS 2 service client as rmw_cyclonedds would be, in plain Cyclone DDS C with types built by
 * idlc from the same generated IDL as curbd's: its requests and the replies it keeps carry
 * rmw_cyclonedds's request header in the payload (rmw_cyclonedds_wrappers.idl), and it relates a
 * reply to its request by that header alone (rmw_take_response: the client id and the sequence
 * number), as Cyclone's C API has no sample identities. It also publishes a scene.
 *
 * It relays what the test gives it on three private topics (curb_interop/scene,
 * curb_interop/check_request, curb_interop/area_request: ordinary samples of the curb types,
 * decoded by Cyclone's own deserializer), so that the bytes curbd receives are Cyclone's
 * serialization of rmw_cyclonedds's layout, not Curb's:
 *   - the scene, as is, on rt/curb/scene;
 *   - the check request twice (sequence numbers 1 and 2) on rq/curb/check_trajectoriesRequest,
 *     prints "CHECK seq=S code=C n=N valid=0/1... first=i,j,..." for each reply it keeps;
 *   - the area request (sequence number 3) on rq/curb/get_drivable_areaRequest, prints
 *     "AREA seq=3 code=C rows=R cols=K slices=S sum0=A sum=B".
 * Finally "FOREIGN n=N": replies on the reply topics that were not its own (other requesters').
 * Exits 0 when every reply came, 1 on timeout or error.
 *
 * usage: curb_cyclone_requester DOMAIN TIMEOUT_S CLIENT_ID   (configure Cyclone with CYCLONEDDS_URI) */
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "curb_msgs/msg/Scene.h"
#include "curb_msgs/srv/CheckTrajectories.h"
#include "curb_msgs/srv/GetDrivableArea.h"
#include "dds/dds.h"
#include "rmw_cyclonedds_wrappers.h"

static void die(const char* what, dds_return_t rc) {
  fprintf(stderr, "cyclone_requester: %s: %s\n", what, dds_strretcode(rc < 0 ? -rc : rc));
  exit(1);
}

/* The descriptor of a wrapper type under the service type name ROS 2 uses for it (rmw_cyclonedds
 * names its request and response types after the message, not after the header it adds), without
 * XTypes type information: curbd's Fast DDS types carry none, so matching is by name. */
/* The copies live until main frees them after deleting the participant (the topics use them). */
static dds_topic_descriptor_t* renamed_copies[8];
static int renamed_count = 0;

static dds_topic_descriptor_t* renamed(const dds_topic_descriptor_t* d, const char* type_name) {
  dds_topic_descriptor_t copy = {d->m_size, d->m_align, d->m_flagset & ~(uint32_t)DDS_TOPIC_XTYPES_METADATA,
                                 d->m_nkeys, type_name, d->m_keys, d->m_nops, d->m_ops, d->m_meta,
                                 {NULL, 0}, {NULL, 0}, d->restrict_data_representation};
  dds_topic_descriptor_t* out = malloc(sizeof *out);
  if (out == NULL || renamed_count == (int)(sizeof renamed_copies / sizeof renamed_copies[0])) {
    fprintf(stderr, "cyclone_requester: cannot keep another type descriptor\n");
    exit(1);
  }
  memcpy(out, &copy, sizeof copy);
  renamed_copies[renamed_count++] = out;
  return out;
}

static dds_entity_t topic(dds_entity_t pp, const dds_topic_descriptor_t* desc, const char* name) {
  dds_entity_t t = dds_create_topic(pp, desc, name, NULL, NULL);
  if (t < 0) die(name, t);
  return t;
}

static dds_qos_t* reliable(int32_t depth, int transient_local) {
  dds_qos_t* qos = dds_create_qos();
  dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_durability(qos, transient_local ? DDS_DURABILITY_TRANSIENT_LOCAL : DDS_DURABILITY_VOLATILE);
  dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, depth);
  return qos;
}

static dds_entity_t reader(dds_entity_t pp, dds_entity_t t, int32_t depth) {
  dds_qos_t* qos = reliable(depth, 0);
  dds_entity_t r = dds_create_reader(pp, t, qos, NULL);
  dds_delete_qos(qos);
  if (r < 0) die("dds_create_reader", r);
  return r;
}

static dds_entity_t writer(dds_entity_t pp, dds_entity_t t) {
  dds_qos_t* qos = reliable(10, 0);
  dds_entity_t w = dds_create_writer(pp, t, qos, NULL);
  dds_delete_qos(qos);
  if (w < 0) die("dds_create_writer", w);
  return w;
}

static dds_time_t g_until;

static int expired(void) { return dds_time() >= g_until; }

/* Waits until `w` has matched a reader (rclcpp's wait_for_service). */
static int wait_publication_matched(dds_entity_t w) {
  dds_publication_matched_status_t st;
  while (!expired()) {
    if (dds_get_publication_matched_status(w, &st) == 0 && st.current_count > 0) return 1;
    dds_sleepfor(DDS_MSECS(10));
  }
  return 0;
}

static int wait_subscription_matched(dds_entity_t r) {
  dds_subscription_matched_status_t st;
  while (!expired()) {
    if (dds_get_subscription_matched_status(r, &st) == 0 && st.current_count > 0) return 1;
    dds_sleepfor(DDS_MSECS(10));
  }
  return 0;
}

/* Takes one sample of `r` (an input topic) into a loan; 0 on timeout. */
static int take_one(dds_entity_t r, void** sample) {
  dds_sample_info_t info;
  while (!expired()) {
    sample[0] = NULL;
    if (dds_take(r, sample, &info, 1, 1) > 0) {
      if (info.valid_data) return 1;
      dds_return_loan(r, sample, 1);
    }
    dds_sleepfor(DDS_MSECS(5));
  }
  return 0;
}

static unsigned g_foreign = 0;

static void print_check(const curb_interop_CheckResponseWithHeader* r) {
  const curb_msgs_srv_dds__CheckTrajectories_Response_* resp = &r->response;
  printf("CHECK seq=%" PRId64 " code=%d n=%u valid=", r->seq, resp->status.code, resp->verdicts._length);
  for (uint32_t i = 0; i < resp->verdicts._length; ++i) putchar(resp->verdicts._buffer[i].is_valid ? '1' : '0');
  printf(" first=");
  for (uint32_t i = 0; i < resp->verdicts._length; ++i) {
    printf("%s%d", i ? "," : "", resp->verdicts._buffer[i].first_violation_index);
  }
  printf(" message=%s\n", resp->status.message ? resp->status.message : "");
}

static void print_area(const curb_interop_AreaResponseWithHeader* r) {
  const curb_msgs_msg_dds__DrivableArea_* a = &r->response.area;
  long long sum0 = 0, sum_all = 0;
  for (uint32_t k = 0; k < a->slices._length; ++k) {
    const curb_msgs_msg_dds__MaskSlice_* s = &a->slices._buffer[k];
    for (uint32_t i = 0; i < s->free_probability._length; ++i) {
      sum_all += s->free_probability._buffer[i];
      if (k == 0) sum0 += s->free_probability._buffer[i];
    }
  }
  printf("AREA seq=%" PRId64 " code=%d rows=%u cols=%u slices=%u sum0=%lld sum=%lld message=%s\n", r->seq,
         r->response.status.code, a->rows, a->cols, a->slices._length, sum0, sum_all,
         r->response.status.message ? r->response.status.message : "");
}

/* Takes replies of `r` until the one with (guid, seq) arrives; the others are foreign. */
static int await_reply(dds_entity_t r, uint64_t guid, int64_t seq, int is_check) {
  void* samples[16];
  dds_sample_info_t infos[16];
  while (!expired()) {
    memset(samples, 0, sizeof samples);
    const dds_return_t n = dds_take(r, samples, infos, 16, 16);
    int found = 0;
    for (dds_return_t i = 0; i < n; ++i) {
      if (!infos[i].valid_data) continue;
      /* rmw_take_response: a reply is the client's when its header names the client. */
      const uint64_t g = is_check ? ((curb_interop_CheckResponseWithHeader*)samples[i])->guid
                                  : ((curb_interop_AreaResponseWithHeader*)samples[i])->guid;
      const int64_t s = is_check ? ((curb_interop_CheckResponseWithHeader*)samples[i])->seq
                                 : ((curb_interop_AreaResponseWithHeader*)samples[i])->seq;
      if (g != guid) {
        ++g_foreign;
        continue;
      }
      if (is_check) {
        print_check(samples[i]);
      } else {
        print_area(samples[i]);
      }
      if (s == seq) found = 1;
    }
    if (n > 0) dds_return_loan(r, samples, n);
    if (found) return 1;
    dds_sleepfor(DDS_MSECS(2));
  }
  return 0;
}

int main(int argc, char** argv) {
  if (argc != 4) {
    fprintf(stderr, "usage: curb_cyclone_requester DOMAIN TIMEOUT_S CLIENT_ID\n");
    return 2;
  }
  const dds_domainid_t domain = (dds_domainid_t)atoi(argv[1]);
  g_until = dds_time() + (dds_time_t)(atof(argv[2]) * 1e9);
  const uint64_t client_id = strtoull(argv[3], NULL, 0);
  dds_entity_t pp = dds_create_participant(domain, NULL, NULL);
  if (pp < 0) die("dds_create_participant", pp);

  dds_entity_t scene_in = reader(pp, topic(pp, &curb_msgs_msg_dds__Scene__desc, "curb_interop/scene"), 1);
  dds_entity_t check_in = reader(
      pp, topic(pp, &curb_msgs_srv_dds__CheckTrajectories_Request__desc, "curb_interop/check_request"), 1);
  dds_entity_t area_in =
      reader(pp, topic(pp, &curb_msgs_srv_dds__GetDrivableArea_Request__desc, "curb_interop/area_request"), 1);

  dds_entity_t scene_out = writer(pp, topic(pp, &curb_msgs_msg_dds__Scene__desc, "rt/curb/scene"));
  dds_entity_t check_req = writer(
      pp, topic(pp,
                renamed(&curb_interop_CheckRequestWithHeader_desc, "curb_msgs::srv::dds_::CheckTrajectories_Request_"),
                "rq/curb/check_trajectoriesRequest"));
  dds_entity_t check_rep = reader(
      pp,
      topic(pp, renamed(&curb_interop_CheckResponseWithHeader_desc, "curb_msgs::srv::dds_::CheckTrajectories_Response_"),
            "rr/curb/check_trajectoriesReply"),
      64);
  dds_entity_t area_req = writer(
      pp, topic(pp, renamed(&curb_interop_AreaRequestWithHeader_desc, "curb_msgs::srv::dds_::GetDrivableArea_Request_"),
                "rq/curb/get_drivable_areaRequest"));
  dds_entity_t area_rep = reader(
      pp,
      topic(pp, renamed(&curb_interop_AreaResponseWithHeader_desc, "curb_msgs::srv::dds_::GetDrivableArea_Response_"),
            "rr/curb/get_drivable_areaReply"),
      64);

  int ok = wait_publication_matched(scene_out) && wait_publication_matched(check_req) &&
           wait_subscription_matched(check_rep) && wait_publication_matched(area_req) &&
           wait_subscription_matched(area_rep);
  if (!ok) fprintf(stderr, "cyclone_requester: curbd's endpoints did not match in time\n");

  void* in[1] = {NULL};
  if (ok && (ok = take_one(scene_in, in))) {
    dds_return_t rc = dds_write(scene_out, in[0]);
    if (rc < 0) die("dds_write(scene)", rc);
    printf("SCENE sent\n");
    dds_return_loan(scene_in, in, 1);
  }
  if (ok && (ok = take_one(check_in, in))) {
    curb_interop_CheckRequestWithHeader wrapped;
    wrapped.guid = client_id;
    wrapped.request = *(const curb_msgs_srv_dds__CheckTrajectories_Request_*)in[0];
    for (int64_t seq = 1; seq <= 2 && ok; ++seq) {
      wrapped.seq = seq;
      dds_return_t rc = dds_write(check_req, &wrapped);
      if (rc < 0) die("dds_write(check request)", rc);
      ok = await_reply(check_rep, client_id, seq, 1);
    }
    dds_return_loan(check_in, in, 1);
  }
  if (ok && (ok = take_one(area_in, in))) {
    curb_interop_AreaRequestWithHeader wrapped;
    wrapped.guid = client_id;
    wrapped.seq = 3;
    wrapped.request = *(const curb_msgs_srv_dds__GetDrivableArea_Request_*)in[0];
    dds_return_t rc = dds_write(area_req, &wrapped);
    if (rc < 0) die("dds_write(area request)", rc);
    ok = await_reply(area_rep, client_id, 3, 0);
    dds_return_loan(area_in, in, 1);
  }
  printf("FOREIGN n=%u\n", g_foreign);
  fflush(stdout);
  dds_delete(pp);
  for (int i = 0; i < renamed_count; ++i) free(renamed_copies[i]);
  if (!ok) {
    fprintf(stderr, "cyclone_requester: timed out\n");
    return 1;
  }
  return 0;
}
