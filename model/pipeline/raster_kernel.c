/* One band of a frame's rows rasterized against its depth buffer, compiled: the
 * fast path of the NumPy band of visible._last_writers (raster.raster_batches,
 * whose arithmetic it repeats step for step), equal to it in every output
 * (tests/test_compiled_raster.py).
 *
 * The pieces in stream order, each piece's rows of the band in order, each
 * row's span from its three edge functions in integers (raster.span_bounds),
 * each pixel's depth code from the span's start and step
 * (raster._span_depth, _raster_rows), and the early depth test one fragment
 * after the other, which is what NumPy's batches compute with sorts and
 * running minima. A fragment that passes sets the pixel's depth and last
 * writer and counts for its input triangle. What the shading needs of the
 * band is kept: the spans that hold a passing fragment (no other span can
 * show) and the colour DDA's longest walk over every span.
 *
 * -ffp-contract=off keeps every multiply and add NumPy's (no fused multiply-add). */

#include <math.h>
#include <stdint.h>

struct gbump_raster {
    int64_t pieces;
    const int64_t *px0, *px1, *py0, *py1;   /* bounding boxes, py0 and py1 the frame's */
    int64_t row0, row1;                       /* the band: rows row0 .. row1 - 1 */
    const int64_t *edge_a, *edge_b, *edge_c, *bias;   /* pieces x 3 */
    int64_t half;
    const int64_t *x, *y;                     /* pieces x 3: corner 0 is read */
    const double *z;                          /* pieces x 3: corner 0 is read */
    const double *dzdx, *dzdy;                /* pieces: np.einsum("sk,sk->s", z, edge_a or b) / area */
    int64_t top;                              /* 2**depth_bits - 1 */
    int64_t width;
    int64_t wide;                             /* 1: the depth buffer is int64, 0: uint32 */
    void *zbuf;
    int32_t *owner;
    const int64_t *source;
    int64_t *per_source;                      /* += passing fragments per input triangle */
    int64_t capacity;                         /* of the span arrays */
    int64_t *span_piece, *span_y, *span_x0, *span_x1;
    int64_t spans;                            /* out */
    int64_t steps;                            /* out: the colour DDA's longest walk */
};

static int64_t floor_div(int64_t n, int64_t d) {   /* d > 0, as NumPy's // */
    const int64_t q = n / d;
    return (n % d != 0 && n < 0) ? q - 1 : q;
}

int gbump_raster(struct gbump_raster *r) {
    const int64_t h = r->half, width = r->width, top = r->top;
    uint32_t *z32 = r->zbuf;
    int64_t *z64 = r->zbuf;
    int64_t spans = 0, steps = 0;
    for (int64_t p = 0; p < r->pieces; ++p) {
        const int64_t first = r->py0[p] > r->row0 ? r->py0[p] : r->row0;
        const int64_t last = r->py1[p] < r->row1 - 1 ? r->py1[p] : r->row1 - 1;
        const double dz = r->dzdx[p] * (double)(2 * h);
        for (int64_t py = first; py <= last; ++py) {
            const int64_t yc = (2 * py + 1) * h;
            int64_t lo = r->px0[p], hi = r->px1[p];
            for (int k = 0; k < 3; ++k) {
                const int64_t a = r->edge_a[3 * p + k], bias = r->bias[3 * p + k];
                const int64_t kk = r->edge_b[3 * p + k] * yc + r->edge_c[3 * p + k];
                const int64_t step = 2 * a * h;
                if (a > 0) {
                    const int64_t from = -floor_div(-(bias - kk - a * h), step);
                    if (from > lo) lo = from;
                } else if (a < 0) {
                    const int64_t to = floor_div(kk - bias + a * h, -step);
                    if (to < hi) hi = to;
                } else if (kk < bias) {
                    hi = lo - 1;
                }
            }
            if (hi < lo) continue;
            const int64_t walk = (hi - r->px0[p]) + (py - r->py0[p]);
            if (walk > steps) steps = walk;
            const double z0 = (r->z[3 * p] + r->dzdx[p] * (double)((2 * lo + 1) * h - r->x[3 * p]))
                              + r->dzdy[p] * (double)(yc - r->y[3 * p]);
            int64_t passed = 0;
            for (int64_t x = lo; x <= hi; ++x) {
                const double d = floor((z0 + dz * (double)(x - lo)) * (double)top + 0.5);
                const int64_t depth = d < 0 ? 0 : d > (double)top ? top : (int64_t)d;
                const int64_t pix = py * width + x;
                if (r->wide ? depth < z64[pix] : depth < (int64_t)z32[pix]) {
                    if (r->wide) z64[pix] = depth; else z32[pix] = (uint32_t)depth;
                    r->owner[pix] = (int32_t)p;
                    ++passed;
                }
            }
            if (passed) {
                if (spans == r->capacity) return 1;
                r->per_source[r->source[p]] += passed;
                r->span_piece[spans] = p;
                r->span_y[spans] = py;
                r->span_x0[spans] = lo;
                r->span_x1[spans] = hi;
                ++spans;
            }
        }
    }
    r->spans = spans;
    r->steps = steps;
    return 0;
}
