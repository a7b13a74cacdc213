/*
 * The sampling of teleopmodels/controller_fmi.py (ControllerFace.start_sampling and
 * sample_due), shared by the C controllers: the law is sampled at start + k P, in
 * integer nanosecond ticks, or at every communication point when P = 0.
 */
#ifndef TELEOP_SAMPLING_H
#define TELEOP_SAMPLING_H

#include <math.h>

#define TICKS 1e9

typedef struct {
    long long period, first, next; /* ticks */
} Sampling;

/* timebase.nearest_tick */
static long long nearest_tick(double seconds) { return (long long)nearbyint(seconds * TICKS); }

/* Take `start` (s) as the first sample instant, samples every `period` (s); the first
   next_event_time (inf: every communication point). */
static double sampling_start(Sampling *s, double period, double start)
{
    s->period = nearest_tick(period);
    s->first = nearest_tick(start);
    s->next = s->first + s->period;
    return s->period ? (double)s->next / TICKS : INFINITY;
}

/* Whether the law is sampled at the end t_end (s) of a step; if so, the next instant
   after it goes to *next_event (s). */
static int sampling_due(Sampling *s, double t_end, double *next_event)
{
    if (!s->period) return 1;
    long long now = nearest_tick(t_end);
    if (now < s->next) return 0;
    s->next = s->first + ((now - s->first) / s->period + 1) * s->period;
    *next_event = (double)s->next / TICKS;
    return 1;
}

#endif
