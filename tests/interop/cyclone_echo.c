/* A subscriber of the iwm soil data built with Cyclone DDS (another vendor than the graph's
 * Fast DDS), typed by idlc from the same idl/ files. It prints every SoilSurface,
 * SoilAssessment and ContainerStatus it receives as one JSON line on stdout, with the DDS
 * instance handle the sample arrived on and whether that handle is the one Cyclone computes
 * from the sample's own key (the writer's key hash and ours agree).
 *
 *   iwm_cyclone_echo [--domain N] [--timeout S] [--ros2]
 *
 * With --ros2 it also subscribes to the ROS 2 mirror of the same data (ros2.enabled): the
 * topics rt/iwm/soil/surface, rt/iwm/soil/surface/target, rt/iwm/soil/assessment and
 * rt/iwm/greenhouse/container_status with ROS 2's type names (iwm_msgs::msg::dds_::..._,
 * geometry_msgs::msg::dds_::PointStamped_), as rmw_cyclonedds would.
 *
 * Runs until SIGINT/SIGTERM or S seconds (default 120). CYCLONEDDS_URI selects the network
 * (tests/interop/cyclone-loopback.xml keeps it on 127.0.0.1). Exit status 0 when at least one
 * sample of each topic arrived, 1 otherwise, 2 on bad arguments or a DDS error.
 */
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dds/dds.h"
#include "geometry_msgs.h"
#include "greenhouse.h"
#include "iwm_msgs.h"
#include "soil.h"

static volatile sig_atomic_t stop_requested = 0;
static void on_signal(int sig) {
  (void)sig;
  stop_requested = 1;
}

/* JSON string with the characters JSON requires escaped. */
static void put_str(const char* s) {
  putchar('"');
  for (const unsigned char* p = (const unsigned char*)(s ? s : ""); *p; ++p) {
    if (*p == '"' || *p == '\\') {
      printf("\\%c", *p);
    } else if (*p < 0x20) {
      printf("\\u%04x", *p);
    } else {
      putchar(*p);
    }
  }
  putchar('"');
}

/* JSON has no NaN or infinity: print null so the checker sees them. */
static void put_num(double v) {
  if (isfinite(v)) {
    printf("%.17g", v);
  } else {
    printf("null");
  }
}

static void put_xyz(const char* name, double x, double y, double z) {
  printf(",\"%s\":[", name);
  put_num(x);
  putchar(',');
  put_num(y);
  putchar(',');
  put_num(z);
  putchar(']');
}

static void put_vec(const char* name, const struct iwm_msg_Vector3* v) {
  put_xyz(name, v->x, v->y, v->z);
}

static void put_common(const char* topic, const char* container_id, const dds_sample_info_t* info,
                       dds_entity_t reader, const void* sample) {
  const dds_instance_handle_t own = dds_lookup_instance(reader, sample);
  printf("{\"topic\":\"%s\",\"container_id\":", topic);
  put_str(container_id);
  printf(",\"instance\":\"%016llx\",\"key_matches\":%s", (unsigned long long)info->instance_handle,
         own == info->instance_handle ? "true" : "false");
}

static void print_surface(const iwm_msg_SoilSurface* s, const dds_sample_info_t* info,
                          dds_entity_t reader) {
  put_common("iwm/soil/surface", s->container_id, info, reader, s);
  printf(",\"request_id\":");
  put_str(s->request_id);
  printf(",\"status\":");
  put_str(s->status);
  put_vec("center", &s->center);
  put_vec("g_min", &s->g_min);
  put_vec("target", &s->target);
  printf(",\"plane\":[");
  for (int i = 0; i < 4; ++i) {
    if (i) putchar(',');
    put_num(s->plane[i]);
  }
  printf("],\"inliers\":%u,\"tilt_deg\":", s->inliers);
  put_num(s->tilt_deg);
  printf(",\"timings\":%u,\"soil_pixels\":%u,\"soil_lightness\":", s->timings._length,
         s->soil_pixels);
  put_num(s->soil_lightness);
  printf("}\n");
}

static void print_assessment(const iwm_msg_SoilAssessment* a, const dds_sample_info_t* info,
                             dds_entity_t reader) {
  put_common("iwm/soil/assessment", a->container_id, info, reader, a);
  printf(",\"visit_id\":");
  put_str(a->visit_id);
  printf(",\"available_water_pct\":");
  put_num(a->available_water_pct);
  printf(",\"band\":");
  put_str(a->band);
  printf(",\"confidence\":");
  put_num(a->confidence);
  printf(",\"modalities\":[");
  for (uint32_t i = 0; i < a->modalities._length; ++i) {
    if (i) putchar(',');
    put_str(a->modalities._buffer[i].modality);
  }
  printf("],\"vwc\":");
  put_num(a->vwc);
  printf(",\"compliance_m_per_n\":");
  put_num(a->compliance_m_per_n);
  printf("}\n");
}

static void print_status(const iwm_msg_ContainerStatus* c, const dds_sample_info_t* info,
                         dds_entity_t reader) {
  put_common("iwm/greenhouse/container_status", c->container_id, info, reader, c);
  printf(",\"slot\":");
  put_str(c->slot);
  printf(",\"texture\":");
  put_str(c->texture);
  printf(",\"location\":");
  put_str(c->location);
  printf(",\"taw_mm\":");
  put_num(c->taw_mm);
  printf(",\"depletion_mm\":");
  put_num(c->depletion_mm);
  printf(",\"available_water_pct\":");
  put_num(c->available_water_pct);
  printf(",\"visits\":%u}\n", c->visits);
}

/* The ROS 2 mirror: no key; the header is ROS 2's (stamp sec/nanosec, frame_id). */
static void put_ros_common(const char* topic, const char* container_id,
                           const struct std_msgs_msg_dds__Header_* h) {
  printf("{\"topic\":\"%s\",\"container_id\":", topic);
  put_str(container_id);
  printf(",\"stamp_sec\":%d,\"stamp_nanosec\":%u,\"frame_id\":", h->stamp.sec, h->stamp.nanosec);
  put_str(h->frame_id);
}

static void put_point(const char* name, const struct geometry_msgs_msg_dds__Point_* p) {
  put_xyz(name, p->x, p->y, p->z);
}

static void print_ros_surface(const iwm_msgs_msg_dds__SoilSurface_* s, const dds_sample_info_t* info,
                              dds_entity_t reader) {
  (void)info;
  (void)reader;
  put_ros_common("rt/iwm/soil/surface", s->container_id, &s->header);
  printf(",\"request_id\":");
  put_str(s->request_id);
  printf(",\"status\":");
  put_str(s->status);
  put_point("center", &s->center);
  put_point("target", &s->target);
  printf(",\"inliers\":%u}\n", s->inliers);
}

static void print_ros_target(const geometry_msgs_msg_dds__PointStamped_* p,
                             const dds_sample_info_t* info, dds_entity_t reader) {
  (void)info;
  (void)reader;
  put_ros_common("rt/iwm/soil/surface/target", "", &p->header);
  put_point("point", &p->point);
  printf("}\n");
}

static void print_ros_assessment(const iwm_msgs_msg_dds__SoilAssessment_* a,
                                 const dds_sample_info_t* info, dds_entity_t reader) {
  (void)info;
  (void)reader;
  put_ros_common("rt/iwm/soil/assessment", a->container_id, &a->header);
  printf(",\"visit_id\":");
  put_str(a->visit_id);
  printf(",\"available_water_pct\":");
  put_num(a->available_water_pct);
  printf(",\"band\":");
  put_str(a->band);
  printf(",\"modalities\":%u}\n", a->modalities._length);
}

static void print_ros_status(const iwm_msgs_msg_dds__ContainerStatus_* c,
                             const dds_sample_info_t* info, dds_entity_t reader) {
  (void)info;
  (void)reader;
  put_ros_common("rt/iwm/greenhouse/container_status", c->container_id, &c->header);
  printf(",\"available_water_pct\":");
  put_num(c->available_water_pct);
  printf(",\"visits\":%u}\n", c->visits);
}

typedef void (*print_fn)(const void*, const dds_sample_info_t*, dds_entity_t);

struct topic_reader {
  const char* name;
  const dds_topic_descriptor_t* desc;
  print_fn print;
  dds_entity_t reader;
  unsigned long count;
};

static int drain(struct topic_reader* tr) {
  void* samples[8] = {NULL};
  dds_sample_info_t infos[8];
  int n;
  while ((n = dds_take(tr->reader, samples, infos, 8, 8)) > 0) {
    for (int i = 0; i < n; ++i) {
      if (!infos[i].valid_data) continue;
      tr->print(samples[i], &infos[i], tr->reader);
      ++tr->count;
    }
    fflush(stdout);
    dds_return_loan(tr->reader, samples, n);
  }
  return n < 0 ? n : 0;
}

int main(int argc, char** argv) {
  long domain = 0;
  double timeout_s = 120.0;
  int ros2 = 0;
  for (int i = 1; i < argc; ++i) {
    if (strcmp(argv[i], "--domain") == 0 && i + 1 < argc) {
      char* end = NULL;
      domain = strtol(argv[++i], &end, 10);
      if (*end != '\0' || domain < 0 || domain > 232) {
        fprintf(stderr, "cyclone_echo: --domain must be 0-232\n");
        return 2;
      }
    } else if (strcmp(argv[i], "--timeout") == 0 && i + 1 < argc) {
      char* end = NULL;
      timeout_s = strtod(argv[++i], &end);
      if (*end != '\0' || !(timeout_s > 0.0)) {
        fprintf(stderr, "cyclone_echo: --timeout must be > 0 seconds\n");
        return 2;
      }
    } else if (strcmp(argv[i], "--ros2") == 0) {
      ros2 = 1;
    } else if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
      printf("usage: iwm_cyclone_echo [--domain N] [--timeout S] [--ros2]\n"
             "Prints iwm soil surfaces, assessments and container statuses as JSON lines;\n"
             "--ros2: also their ROS 2 mirror (rt/iwm/..., ROS 2 type names).\n");
      return 0;
    } else {
      fprintf(stderr, "cyclone_echo: unknown argument '%s' (see --help)\n", argv[i]);
      return 2;
    }
  }
  signal(SIGINT, on_signal);
  signal(SIGTERM, on_signal);

  const dds_entity_t participant = dds_create_participant((dds_domainid_t)domain, NULL, NULL);
  if (participant < 0) {
    fprintf(stderr, "cyclone_echo: dds_create_participant: %s\n", dds_strretcode(-participant));
    return 2;
  }
  /* The graph's "state" QoS class (config/dds/qos.xml): reliable, transient local, latest per
   * key. A late joiner gets the latest sample of every container. */
  dds_qos_t* qos = dds_create_qos();
  dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(10));
  dds_qset_durability(qos, DDS_DURABILITY_TRANSIENT_LOCAL);
  dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 1);

  struct topic_reader readers[] = {
      {"iwm/soil/surface", &iwm_msg_SoilSurface_desc, (print_fn)print_surface, 0, 0},
      {"iwm/soil/assessment", &iwm_msg_SoilAssessment_desc, (print_fn)print_assessment, 0, 0},
      {"iwm/greenhouse/container_status", &iwm_msg_ContainerStatus_desc, (print_fn)print_status, 0,
       0},
      {"rt/iwm/soil/surface", &iwm_msgs_msg_dds__SoilSurface__desc, (print_fn)print_ros_surface, 0,
       0},
      {"rt/iwm/soil/surface/target", &geometry_msgs_msg_dds__PointStamped__desc,
       (print_fn)print_ros_target, 0, 0},
      {"rt/iwm/soil/assessment", &iwm_msgs_msg_dds__SoilAssessment__desc,
       (print_fn)print_ros_assessment, 0, 0},
      {"rt/iwm/greenhouse/container_status", &iwm_msgs_msg_dds__ContainerStatus__desc,
       (print_fn)print_ros_status, 0, 0},
  };
  const int n_readers = ros2 ? (int)(sizeof readers / sizeof readers[0]) : 3;
  const dds_entity_t waitset = dds_create_waitset(participant);
  int rc = 0;
  for (int i = 0; i < n_readers && rc == 0; ++i) {
    /* The ROS 2 mirror keeps its last 10 samples (not one per key: it has none). */
    if (i == 3) dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 10);
    const dds_entity_t topic = dds_create_topic(participant, readers[i].desc, readers[i].name, NULL, NULL);
    if (topic < 0) {
      fprintf(stderr, "cyclone_echo: topic %s: %s\n", readers[i].name, dds_strretcode(-topic));
      rc = 2;
      break;
    }
    readers[i].reader = dds_create_reader(participant, topic, qos, NULL);
    if (readers[i].reader < 0) {
      fprintf(stderr, "cyclone_echo: reader %s: %s\n", readers[i].name,
              dds_strretcode(-readers[i].reader));
      rc = 2;
      break;
    }
    dds_set_status_mask(readers[i].reader, DDS_DATA_AVAILABLE_STATUS);
    dds_waitset_attach(waitset, readers[i].reader, (dds_attach_t)i);
  }
  dds_delete_qos(qos);
  if (rc == 0) {
    fprintf(stderr, "cyclone_echo: ready on domain %ld\n", domain);
    const dds_time_t deadline = dds_time() + (dds_duration_t)(timeout_s * 1e9);
    while (!stop_requested && dds_time() < deadline) {
      dds_attach_t triggered[8];
      const dds_return_t n = dds_waitset_wait(waitset, triggered, 8, DDS_MSECS(200));
      if (n < 0) {
        fprintf(stderr, "cyclone_echo: wait: %s\n", dds_strretcode(-n));
        rc = 2;
        break;
      }
      for (int i = 0; i < n_readers; ++i) {
        if (drain(&readers[i]) < 0) rc = 2;
      }
    }
    for (int i = 0; i < n_readers && rc == 0; ++i) {
      if (drain(&readers[i]) < 0) rc = 2;
    }
  }
  unsigned long missing = 0;
  for (int i = 0; i < n_readers; ++i) {
    fprintf(stderr, "cyclone_echo: %s: %lu samples\n", readers[i].name, readers[i].count);
    if (readers[i].count == 0) ++missing;
  }
  dds_delete(participant);
  if (rc != 0) return rc;
  return missing == 0 ? 0 : 1;
}
