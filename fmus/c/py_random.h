/*
 * CPython's random.Random in C, draw for draw: the Mersenne Twister MT19937 seeded as
 * random.Random(seed) seeds it from an integer (init_by_array over the 32-bit words of
 * abs(seed)), random() as its 53-bit double, and uniform, gauss, gammavariate as
 * Lib/random.py computes them (the same operations in the same order, calling the same
 * libm functions: a C twin draws the pythonfmu model's stream to the bit on the same
 * machine). The algorithms are those of Python 3.11's Lib/random.py; the tests compare
 * the twin with the pythonfmu channel under the Python in use.
 */
#ifndef TELEOP_PY_RANDOM_H
#define TELEOP_PY_RANDOM_H

#include <math.h>
#include <stdint.h>

#define PY_MT_N 624
#define PY_MT_M 397

typedef struct {
    uint32_t mt[PY_MT_N];
    int index;
    int has_gauss;      /* gauss() makes two values: the second waits in gauss_next */
    double gauss_next;
} PyRandom;

static void py_init_genrand(PyRandom *r, uint32_t s)
{
    r->mt[0] = s;
    for (uint32_t i = 1; i < PY_MT_N; i++) r->mt[i] = 1812433253U * (r->mt[i - 1] ^ (r->mt[i - 1] >> 30)) + i;
    r->index = PY_MT_N;
}

/* random.Random(seed) for an integer seed that fits 32 bits once made positive. */
static void py_random_seed(PyRandom *r, int64_t seed)
{
    uint32_t key = (uint32_t)(seed < 0 ? -seed : seed), *mt = r->mt;
    uint32_t i = 1;
    py_init_genrand(r, 19650218U);
    for (int k = PY_MT_N; k; k--) {
        mt[i] = (mt[i] ^ ((mt[i - 1] ^ (mt[i - 1] >> 30)) * 1664525U)) + key;  /* one key word: j stays 0 */
        i++;
        if (i >= PY_MT_N) { mt[0] = mt[PY_MT_N - 1]; i = 1; }
    }
    for (int k = PY_MT_N - 1; k; k--) {
        mt[i] = (mt[i] ^ ((mt[i - 1] ^ (mt[i - 1] >> 30)) * 1566083941U)) - i;
        i++;
        if (i >= PY_MT_N) { mt[0] = mt[PY_MT_N - 1]; i = 1; }
    }
    mt[0] = 0x80000000U;
    r->has_gauss = 0;
}

static uint32_t py_random_u32(PyRandom *r)
{
    static const uint32_t mag01[2] = {0x0U, 0x9908b0dfU};
    uint32_t y, *mt = r->mt;
    if (r->index >= PY_MT_N) {
        int kk;
        for (kk = 0; kk < PY_MT_N - PY_MT_M; kk++) {
            y = (mt[kk] & 0x80000000U) | (mt[kk + 1] & 0x7fffffffU);
            mt[kk] = mt[kk + PY_MT_M] ^ (y >> 1) ^ mag01[y & 0x1U];
        }
        for (; kk < PY_MT_N - 1; kk++) {
            y = (mt[kk] & 0x80000000U) | (mt[kk + 1] & 0x7fffffffU);
            mt[kk] = mt[kk + (PY_MT_M - PY_MT_N)] ^ (y >> 1) ^ mag01[y & 0x1U];
        }
        y = (mt[PY_MT_N - 1] & 0x80000000U) | (mt[0] & 0x7fffffffU);
        mt[PY_MT_N - 1] = mt[PY_MT_M - 1] ^ (y >> 1) ^ mag01[y & 0x1U];
        r->index = 0;
    }
    y = mt[r->index++];
    y ^= (y >> 11);
    y ^= (y << 7) & 0x9d2c5680U;
    y ^= (y << 15) & 0xefc60000U;
    y ^= (y >> 18);
    return y;
}

/* random(): a double in [0, 1) from 53 random bits. */
static double py_random(PyRandom *r)
{
    uint32_t a = py_random_u32(r) >> 5, b = py_random_u32(r) >> 6;
    return (a * 67108864.0 + b) * (1.0 / 9007199254740992.0);
}

/* uniform(a, b). */
static double py_uniform(PyRandom *r, double a, double b) { return a + (b - a) * py_random(r); }

/* gauss(mu, sigma): Box-Muller, the second value kept for the next call. */
static double py_gauss(PyRandom *r, double mu, double sigma)
{
    double z = r->gauss_next;
    int had = r->has_gauss;
    r->has_gauss = 0;
    if (!had) {
        double x2pi = py_random(r) * 6.283185307179586;  /* math.tau */
        double g2rad = sqrt(-2.0 * log(1.0 - py_random(r)));
        z = cos(x2pi) * g2rad;
        r->gauss_next = sin(x2pi) * g2rad;
        r->has_gauss = 1;
    }
    return mu + z * sigma;
}

/* gammavariate(alpha, beta) into *out; 0 (nothing drawn) unless alpha > 0 and beta > 0,
   where Python raises "gammavariate: alpha and beta must be > 0.0". */
static int py_gammavariate(PyRandom *r, double alpha, double beta, double *out)
{
    if (alpha <= 0.0 || beta <= 0.0) return 0;
    if (alpha > 1.0) {
        /* computed here, not folded by the compiler: the values random.py gets from libm */
        volatile double four = 4.0, four_and_a_half = 4.5;
        double log4 = log(four), sg_magicconst = 1.0 + log(four_and_a_half);
        double ainv = sqrt(2.0 * alpha - 1.0), bbb = alpha - log4, ccc = alpha + ainv;
        for (;;) {
            double u1 = py_random(r);
            if (!(1e-7 < u1 && u1 < 0.9999999)) continue;
            double u2 = 1.0 - py_random(r);
            double v = log(u1 / (1.0 - u1)) / ainv;
            double x = alpha * exp(v);
            double z = u1 * u1 * u2;
            double rr = bbb + ccc * v - x;
            if (rr + sg_magicconst - 4.5 * z >= 0.0 || rr >= log(z)) {
                *out = x * beta;
                return 1;
            }
        }
    }
    if (alpha == 1.0) {
        *out = -log(1.0 - py_random(r)) * beta;
        return 1;
    }
    const double e = 2.718281828459045;  /* math.e */
    double x;
    for (;;) {
        double u = py_random(r);
        double b = (e + alpha) / e;
        double p = b * u;
        x = p <= 1.0 ? pow(p, 1.0 / alpha) : -log((b - p) / alpha);
        double u1 = py_random(r);
        if (p > 1.0) {
            if (u1 <= pow(x, alpha - 1.0)) break;
        } else if (u1 <= exp(-x)) break;
    }
    *out = x * beta;
    return 1;
}

#endif
