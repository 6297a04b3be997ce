/* The memory floor of a fused seaice step: the bytes a bilinear USL step moves per point, with
 * next to no arithmetic, at two sizes in turn, as `seaice bench --particles A,B --repeats R` times
 * them (block k of both sizes before block k + 1 of either; the median of the per-round ratios).
 *
 * Per point and step the fused step (src/mpm/solver.rs, `g2p_p2g_linear`) reads and writes
 * x, y, vx, vy, area (f64 streams) and the stress (three f64 per point, one stream) and reads the
 * crack count (u8): 65 bytes read, 64 written. Here each of them is read, scaled and written back,
 * point by point. The grid (about a quarter of a node per point) is left out: this is the floor of
 * the points' streams alone. The ratio rate(B) / rate(A) this prints is what the memory hierarchy
 * gives a kernel that does nothing but stream the points: seaice's own ratio is to be read against it.
 *
 * Build and run: gcc -O3 -march=native -o /tmp/stream_floor validation/stream_floor.c
 *                /tmp/stream_floor 204800 3276800 15
 * Prints one line per round and a RESULT line (points per second, median of rounds).
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

typedef struct {
    long n;
    double *x, *y, *vx, *vy, *area, *stress;
    uint8_t *ncr;
    int steps;
} Block;

static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static double *stream(long n, int width, double v) {
    double *p = aligned_alloc(64, (size_t)(n * width) * sizeof(double) + 64);
    if (!p) {
        fprintf(stderr, "stream_floor: out of memory (%ld points)\n", n);
        exit(1);
    }
    for (long i = 0; i < n * width; i++) p[i] = v + 1e-9 * (double)i;
    return p;
}

static Block block(long n) {
    /* the same number of point-steps per block as seaice bench: max(10, 3e7 / n) steps */
    long s = 30000000L / n;
    Block b = {n,
               stream(n, 1, 1.0), stream(n, 1, 2.0), stream(n, 1, 3.0), stream(n, 1, 4.0),
               stream(n, 1, 5.0), stream(n, 3, 6.0), calloc((size_t)n, 1), (int)(s < 10 ? 10 : s)};
    return b;
}

/* one step: every stream read and written once, in the point order */
static void step(Block *b, double a) {
    for (long i = 0; i < b->n; i++) {
        double c = (double)b->ncr[i];
        b->x[i] = b->x[i] * a + c;
        b->y[i] = b->y[i] * a + c;
        b->vx[i] = b->vx[i] * a + c;
        b->vy[i] = b->vy[i] * a + c;
        b->area[i] = b->area[i] * a + c;
        b->stress[3 * i] = b->stress[3 * i] * a + c;
        b->stress[3 * i + 1] = b->stress[3 * i + 1] * a + c;
        b->stress[3 * i + 2] = b->stress[3 * i + 2] * a + c;
    }
}

static double timed(Block *b) {
    double t0 = now();
    for (int s = 0; s < b->steps; s++) step(b, s % 2 ? 1.0000001 : 0.9999999);
    return (double)b->n * b->steps / (now() - t0);
}

static int cmp(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double median(double *v, int n) {
    qsort(v, (size_t)n, sizeof(double), cmp);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

int main(int argc, char **argv) {
    long na = argc > 1 ? atol(argv[1]) : 204800, nb = argc > 2 ? atol(argv[2]) : 3276800;
    int rounds = argc > 3 ? atoi(argv[3]) : 15;
    if (na <= 0 || nb <= 0 || rounds <= 0 || rounds > 1000) {
        fprintf(stderr, "usage: stream_floor A B ROUNDS (points > 0, 1 <= rounds <= 1000)\n");
        return 2;
    }
    Block a = block(na), b = block(nb);
    for (int w = 0; w < 2; w++) { /* warm-up: first touch and the caches */
        step(&a, 1.0);
        step(&b, 1.0);
    }
    double ra[1000], rb[1000], q[1000];
    for (int r = 0; r < rounds; r++) {
        ra[r] = timed(&a);
        rb[r] = timed(&b);
        q[r] = rb[r] / ra[r];
        printf("round %2d: %ld %.4e  %ld %.4e  ratio %.3f\n", r + 1, na, ra[r], nb, rb[r], q[r]);
    }
    double check = a.x[na / 2] + b.x[nb / 2]; /* keeps the stores live */
    printf("RESULT code=stream_floor bytes_per_point=129 A=%ld B=%ld median_A=%.4e median_B=%.4e ratio_median=%.3f (check %.3f)\n",
           na, nb, median(ra, rounds), median(rb, rounds), median(q, rounds), check);
    return 0;
}
