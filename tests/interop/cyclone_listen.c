/* A subscriber written with Eclipse Cyclone DDS — a DDS implementation Inhabit does not use — that
 * listens to one request's frames from inhabitd (Fast DDS) over UDP and checks they all arrive, in
 * order. Its C types come from the same IDL files, compiled by Cyclone's own idlc.
 *   inhabit-cyclone-listen DOMAIN REQUEST_ID TIMEOUT_S
 * Prints "ready" once matched with a frames writer, then "received N frames in order" and exits 0
 * at the request's last frame; exits 1 on a gap or a timeout. */
#include "Service.h"

#include <dds/dds.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

int main(int argc, char** argv)
{
    if (argc != 4) {
        fprintf(stderr, "usage: %s DOMAIN REQUEST_ID TIMEOUT_S\n", argv[0]);
        return 2;
    }
    const dds_domainid_t domain = (dds_domainid_t)atoi(argv[1]);
    const char* request_id = argv[2];
    const double timeout = atof(argv[3]);

    const dds_entity_t participant = dds_create_participant(domain, NULL, NULL);
    if (participant < 0) {
        fprintf(stderr, "dds_create_participant: %s\n", dds_strretcode(-participant));
        return 1;
    }
    const dds_entity_t topic =
        dds_create_topic(participant, &inhabit_msg_MotionFrame_desc, "inhabit/frames", NULL, NULL);
    if (topic < 0) {
        fprintf(stderr, "dds_create_topic: %s\n", dds_strretcode(-topic));
        return 1;
    }
    dds_qos_t* qos = dds_create_qos();
    dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
    dds_qset_durability(qos, DDS_DURABILITY_VOLATILE);
    dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 8192);
    const dds_entity_t reader = dds_create_reader(participant, topic, qos, NULL);
    dds_delete_qos(qos);
    if (reader < 0) {
        fprintf(stderr, "dds_create_reader: %s\n", dds_strretcode(-reader));
        return 1;
    }

    const double start = now_s();
    int ready = 0;
    unsigned long expected = 0;
    int done = 0;
    void* samples[64] = {NULL};
    dds_sample_info_t infos[64];
    while (!done && now_s() - start < timeout) {
        if (!ready) {
            dds_subscription_matched_status_t st;
            if (dds_get_subscription_matched_status(reader, &st) == DDS_RETCODE_OK && st.current_count > 0) {
                ready = 1;
                printf("ready\n");
                fflush(stdout);
            }
        }
        const int n = dds_take(reader, samples, infos, 64, 64);
        if (n < 0) {
            fprintf(stderr, "dds_take: %s\n", dds_strretcode(-n));
            return 1;
        }
        for (int i = 0; i < n; ++i) {
            if (!infos[i].valid_data) {
                continue;
            }
            const inhabit_msg_MotionFrame* f = (const inhabit_msg_MotionFrame*)samples[i];
            if (strcmp(f->request_id, request_id) != 0) {
                continue;
            }
            if (f->frame_index != expected) {
                printf("gap: frame %u after %lu\n", f->frame_index, expected);
                return 1;
            }
            if (f->joint_rotations._length != 22) {
                printf("frame %u has %u joint rotations\n", f->frame_index, f->joint_rotations._length);
                return 1;
            }
            ++expected;
            if (f->last) {
                done = 1;
            }
        }
        dds_return_loan(reader, samples, n);
        if (n == 0) {
            dds_sleepfor(DDS_MSECS(2));
        }
    }
    printf("received %lu frames%s\n", expected, done ? " in order" : " (no last frame: timed out)");
    dds_delete(participant);
    return done ? 0 : 1;
}
