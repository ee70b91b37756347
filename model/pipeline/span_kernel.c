/* The shown fragments of a run of spans, with their expanded attributes: a compiled fast path.
 *
 * gbump_spans() walks each span's pixels in order, keeps those whose last
 * writer (the frame's `owner` buffer) is the span's piece, and gives each
 * kept fragment its span, column and pixel, the span's attribute values
 * expanded along x (interpolate._expand: step · offset, then + start, each
 * rounded as NumPy rounds it; built with -ffp-contract=off) and the colour
 * DDA's code (color_dda.dda_colors: step · offset + start in integers, then
 * min(round(max(C, 0) / 2**F), color_max)). model/pipeline/compiled_spans.py
 * calls it; tests/test_compiled_spans.py holds it equal to the NumPy steps.
 */

#include <stdint.h>

typedef struct {
    int64_t n_spans, width, comps, frac_bits, color_max, capacity;
    const int64_t *piece, *y, *x0, *x1;       /* (n_spans) */
    const int32_t *owner;                     /* (height · width) */
    const double *start, *step;               /* (comps, n_spans) */
    const int64_t *dda_start, *dda_step;      /* (3, n_spans) */
    int64_t *row, *x, *pix;                   /* (capacity) */
    double *values;                           /* (comps, capacity) */
    int64_t *gouraud;                         /* (3, capacity) */
    int64_t count;                            /* written: the fragments kept */
} GbumpSpans;

int gbump_spans(GbumpSpans *io) {
    const GbumpSpans s = *io;
    const int64_t half = s.frac_bits > 0 ? (int64_t)1 << (s.frac_bits - 1) : 0;
    int64_t k = 0;
    for (int64_t r = 0; r < s.n_spans; ++r) {
        const int64_t base = s.y[r] * s.width, piece = s.piece[r];
        for (int64_t x = s.x0[r]; x <= s.x1[r]; ++x) {
            if ((int64_t)s.owner[base + x] != piece) continue;
            if (k == s.capacity) return 1;
            const int64_t offset = x - s.x0[r];
            s.row[k] = r;
            s.x[k] = x;
            s.pix[k] = base + x;
            for (int64_t c = 0; c < s.comps; ++c) {
                double v = s.step[c * s.n_spans + r] * (double)offset;
                v += s.start[c * s.n_spans + r];
                s.values[c * s.capacity + k] = v;
            }
            for (int c = 0; c < 3; ++c) {
                int64_t v = s.dda_step[c * s.n_spans + r] * offset + s.dda_start[c * s.n_spans + r];
                v = v > 0 ? v : 0;
                v = s.frac_bits > 0 ? (v + half) >> s.frac_bits : v << -s.frac_bits;
                s.gouraud[c * s.capacity + k] = v < s.color_max ? v : s.color_max;
            }
            ++k;
        }
    }
    io->count = k;
    return 0;
}
