/* The palette's unit normals and the sort keys of their steps of 1e-9, compiled: the fast path
 * of _unit_keys in gbump.model.spec.palette, which it equals bit for bit
 * (tests/test_power_table_palette.py).
 *
 * NumPy makes each row unit (the norm summed x², then y², then z², one
 * division per component), scales it by 1e9, rounds it to the nearest
 * integer (half to even), then packs each row's key (x and y of the steps)
 * with its number for the sort: eight passes over a map's rows, each writing
 * an array of its own. Here it is one pass that writes the unit rows and the
 * keys, with the same operations in the same order (built without fused
 * multiply-adds: gbump.model.compiled). A step beyond ±1e9 (only a row of
 * zeros, or one too short to make unit, makes one: its unit row is NaN) ends
 * the pass, and the caller's NumPy path tells it. */

#include <math.h>
#include <stdint.h>

struct gbump_keys {
    int64_t n;             /* rows */
    int64_t bits;          /* of a row's number, at least 2: the key keeps its 64 - bits high bits */
    const double *rows;    /* n x 3 */
    double *points;        /* out, n x 3: each row made unit */
    uint64_t *packed;      /* out, n: the key's high bits, then the row's number */
};

#define STEPS 1000000000LL   /* 1e9: a unit component's steps lie in [-STEPS, STEPS] */

int gbump_keys(struct gbump_keys *s) {
    const int64_t bits = s->bits;
    for (int64_t i = 0; i < s->n; ++i) {
        const double *r = s->rows + 3 * i;
        const double norm = sqrt((r[0] * r[0] + r[1] * r[1]) + r[2] * r[2]);
        double *p = s->points + 3 * i;
        int64_t q[3];   /* z's step is checked, not kept: the caller compares it where keys tie */
        for (int c = 0; c < 3; ++c) {
            p[c] = r[c] / norm;
            const double step = rint(p[c] * 1e9);
            if (!(step >= -1e9 && step <= 1e9)) return 1;   /* NaN fails both */
            q[c] = (int64_t)step;
        }
        const int64_t key = (q[0] + STEPS) * (2 * STEPS + 1) + (q[1] + STEPS);   /* < 2**62 */
        s->packed[i] = ((uint64_t)(key >> (bits - 2)) << bits) | (uint64_t)i;
    }
    return 0;
}
