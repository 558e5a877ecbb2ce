/* A Cyclone DDS reader of curbd's drivable area, built with idlc from the same generated IDL as
 * curbd's Fast DDS types. Reads one nav_msgs/OccupancyGrid from rt/curb/drivable_area/grid and one
 * curb_msgs/DrivableArea from rt/curb/drivable_area (reliable, transient local: late joiners get
 * the latest), prints a summary line of each and exits 0; exits 1 when nothing arrives in time.
 *
 * usage: curb_cyclone_listener DOMAIN TIMEOUT_S   (configure Cyclone with CYCLONEDDS_URI) */
#include <stdio.h>
#include <stdlib.h>

#include "curb_msgs/msg/DrivableArea.h"
#include "dds/dds.h"
#include "nav_msgs/msg/OccupancyGrid.h"

static dds_entity_t make_reader(dds_entity_t participant, const dds_topic_descriptor_t* desc, const char* name) {
  dds_entity_t topic = dds_create_topic(participant, desc, name, NULL, NULL);
  if (topic < 0) {
    fprintf(stderr, "cyclone_listener: dds_create_topic(%s): %s\n", name, dds_strretcode(-topic));
    exit(1);
  }
  dds_qos_t* qos = dds_create_qos();
  dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_durability(qos, DDS_DURABILITY_TRANSIENT_LOCAL);
  dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 1);
  dds_entity_t reader = dds_create_reader(participant, topic, qos, NULL);
  dds_delete_qos(qos);
  if (reader < 0) {
    fprintf(stderr, "cyclone_listener: dds_create_reader(%s): %s\n", name, dds_strretcode(-reader));
    exit(1);
  }
  return reader;
}

int main(int argc, char** argv) {
  if (argc != 3) {
    fprintf(stderr, "usage: curb_cyclone_listener DOMAIN TIMEOUT_S\n");
    return 2;
  }
  const dds_domainid_t domain = (dds_domainid_t)atoi(argv[1]);
  const double timeout_s = atof(argv[2]);
  dds_entity_t participant = dds_create_participant(domain, NULL, NULL);
  if (participant < 0) {
    fprintf(stderr, "cyclone_listener: dds_create_participant: %s\n", dds_strretcode(-participant));
    return 1;
  }
  dds_entity_t grid_reader =
      make_reader(participant, &nav_msgs_msg_dds__OccupancyGrid__desc, "rt/curb/drivable_area/grid");
  dds_entity_t area_reader =
      make_reader(participant, &curb_msgs_msg_dds__DrivableArea__desc, "rt/curb/drivable_area");

  int have_grid = 0, have_area = 0;
  const dds_time_t until = dds_time() + (dds_time_t)(timeout_s * 1e9);
  while ((!have_grid || !have_area) && dds_time() < until) {
    void* samples[1] = {NULL};
    dds_sample_info_t info;
    if (!have_grid && dds_take(grid_reader, samples, &info, 1, 1) > 0 && info.valid_data) {
      const nav_msgs_msg_dds__OccupancyGrid_* g = samples[0];
      long long sum = 0;
      unsigned occupied = 0;
      for (uint32_t i = 0; i < g->data._length; ++i) {
        sum += g->data._buffer[i];
        occupied += g->data._buffer[i] == 100;
      }
      printf("GRID frame=%s stamp=%d.%09u w=%u h=%u res=%.4f ox=%.6f oy=%.6f qz=%.6f qw=%.6f n=%u sum=%lld occupied=%u\n",
             g->header.frame_id, g->header.stamp.sec, g->header.stamp.nanosec, g->info.width, g->info.height,
             g->info.resolution, g->info.origin.position.x, g->info.origin.position.y,
             g->info.origin.orientation.z, g->info.origin.orientation.w, g->data._length, sum, occupied);
      have_grid = 1;
      dds_return_loan(grid_reader, samples, 1);
    }
    if (!have_area && dds_take(area_reader, samples, &info, 1, 1) > 0 && info.valid_data) {
      const curb_msgs_msg_dds__DrivableArea_* a = samples[0];
      long long sum0 = 0, sum_all = 0;
      for (uint32_t k = 0; k < a->slices._length; ++k) {
        const curb_msgs_msg_dds__MaskSlice_* s = &a->slices._buffer[k];
        for (uint32_t i = 0; i < s->free_probability._length; ++i) {
          sum_all += s->free_probability._buffer[i];
          if (k == 0) sum0 += s->free_probability._buffer[i];
        }
      }
      const double t_last = a->slices._length ? a->slices._buffer[a->slices._length - 1].t_s : -1.0;
      printf("AREA frame=%s stamp=%d.%09u rows=%u cols=%u res=%.4f slices=%u t_last=%.3f ood=%.6f ood_flag=%d sum0=%lld sum=%lld\n",
             a->header.frame_id, a->header.stamp.sec, a->header.stamp.nanosec, a->rows, a->cols, a->resolution_m,
             a->slices._length, t_last, a->ood_score, a->out_of_distribution ? 1 : 0, sum0, sum_all);
      have_area = 1;
      dds_return_loan(area_reader, samples, 1);
    }
    dds_sleepfor(DDS_MSECS(10));
  }
  fflush(stdout);
  dds_delete(participant);
  if (!have_grid || !have_area) {
    fprintf(stderr, "cyclone_listener: timed out (grid %s, area %s)\n", have_grid ? "received" : "missing",
            have_area ? "received" : "missing");
    return 1;
  }
  return 0;
}
