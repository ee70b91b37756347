/* The shown fragments of a run of spans, with their expanded attributes: a compiled fast path.
 *
 * gbump_spans() walks each span's pixels in order, keeps those whose last
 * writer (the frame's `owner` buffer) is the span's piece, and gives each
 * kept fragment its span, column and pixel, the span's attribute values
 * (made once per span from its piece's corners, as interpolate.linear_spans
 * and perspective_spans make them) expanded along x (interpolate._expand:
 * step · offset, then + start, each
 * rounded as NumPy rounds it; built with -ffp-contract=off) and the colour
 * DDA's code (color_dda.dda_colors: step · offset + start in integers, then
 * min(round(max(C, 0) / 2**F), color_max)). model/pipeline/compiled_spans.py
 * calls it; tests/test_compiled_spans.py holds it equal to the NumPy steps.
 */

#include <stdint.h>

#define MAX_COMPS 8

typedef struct {
    int64_t n_spans, width, comps, frac_bits, color_max, capacity;
    const int64_t *piece, *y, *x0, *x1;       /* (n_spans) */
    const int32_t *owner;                     /* (height · width) */
    /* Each span's attribute start and step, and the DDA's, are made here from the pieces'
     * values, as interpolate.linear_spans or perspective_spans (mode 1 or 2) and
     * color_dda.dda_colors make them. */
    int64_t mode;                             /* 1: screen-linear, 2: perspective-correct */
    int64_t half;                             /* raster.Setup.half */
    const int64_t *edge_a, *edge_b, *edge_c;  /* (pieces, 3) */
    const double *corner;                     /* (pieces, 3, comps, or comps - 1 in mode 2) */
    const double *area, *w;                   /* (pieces), (pieces, 3) */
    const int64_t *px0, *py0;                 /* (pieces) */
    const int64_t *dda_start, *dda_gx, *dda_gy;   /* (pieces, 3) */
    int64_t *row, *x, *pix;                   /* (capacity) */
    double *values;                           /* (comps, capacity) */
    int64_t *gouraud;                         /* (3, capacity) */
    int64_t count;                            /* written: the fragments kept */
} GbumpSpans;

/* Σ_k a[k] · v[k·stride], k = 0, 1, 2 in this order (interpolate._weighted). */
static double weighted(const double *a, const double *v, int64_t stride) {
    double out = a[0] * v[0];
    out += a[1] * v[stride];
    out += a[2] * v[2 * stride];
    return out;
}

/* The span's edge functions at its first pixel centre and their step along x
 * (interpolate.span_edges: in integers, then as doubles); its attribute values there and
 * their step (linear_spans: the weighted corners over the area; perspective_spans: the
 * corners weighted by the edges over w, the last component the denominator); and the
 * DDA's (color_dda.dda_colors' start and step of a span). */
static void span_setup(const GbumpSpans *s, int64_t r, double *start, double *step, int64_t *dstart,
                       int64_t *dstep) {
    const int64_t p = s->piece[r];
    const int64_t xc = (2 * s->x0[r] + 1) * s->half, yc = (2 * s->y[r] + 1) * s->half;
    double f0[3], df[3];
    for (int k = 0; k < 3; ++k) {
        f0[k] = (double)(s->edge_a[3 * p + k] * xc + s->edge_b[3 * p + k] * yc + s->edge_c[3 * p + k]);
        df[k] = (double)(2 * s->half * s->edge_a[3 * p + k]);
    }
    if (s->mode == 1) {
        const double *corner = s->corner + 3 * s->comps * p;
        for (int64_t c = 0; c < s->comps; ++c) {
            start[c] = weighted(f0, corner + c, s->comps) / s->area[p];
            step[c] = weighted(df, corner + c, s->comps) / s->area[p];
        }
    } else {
        const int64_t given = s->comps - 1;
        const double *corner = s->corner + 3 * given * p;
        double a[3], b[3];
        for (int k = 0; k < 3; ++k) {
            const double inv_w = 1.0 / s->w[3 * p + k];
            a[k] = f0[k] * inv_w;
            b[k] = df[k] * inv_w;
        }
        const double one[3] = {1.0, 1.0, 1.0};
        for (int64_t c = 0; c < given; ++c) {
            start[c] = weighted(a, corner + c, given);
            step[c] = weighted(b, corner + c, given);
        }
        start[given] = weighted(a, one, 1);
        step[given] = weighted(b, one, 1);
    }
    const int64_t dx = s->x0[r] - s->px0[p], dy = s->y[r] - s->py0[p];
    for (int c = 0; c < 3; ++c) {
        dstart[c] = s->dda_start[3 * p + c] + dx * s->dda_gx[3 * p + c] + dy * s->dda_gy[3 * p + c];
        dstep[c] = s->dda_gx[3 * p + c];
    }
}

int gbump_spans(GbumpSpans *io) {
    const GbumpSpans s = *io;
    if (s.comps > MAX_COMPS) return 2;
    const int64_t half = s.frac_bits > 0 ? (int64_t)1 << (s.frac_bits - 1) : 0;
    double start[MAX_COMPS], step[MAX_COMPS];
    int64_t dstart[3], dstep[3];
    int64_t k = 0;
    for (int64_t r = 0; r < s.n_spans; ++r) {
        const int64_t base = s.y[r] * s.width, piece = s.piece[r];
        int ready = 0;   /* the span's set-up, made at its first shown pixel */
        for (int64_t x = s.x0[r]; x <= s.x1[r]; ++x) {
            if ((int64_t)s.owner[base + x] != piece) continue;
            if (k == s.capacity) return 1;
            if (!ready) {
                span_setup(&s, r, start, step, dstart, dstep);
                ready = 1;
            }
            const int64_t offset = x - s.x0[r];
            s.row[k] = r;
            s.x[k] = x;
            s.pix[k] = base + x;
            for (int64_t c = 0; c < s.comps; ++c) {
                double v = step[c] * (double)offset;
                v += start[c];
                s.values[c * s.capacity + k] = v;
            }
            for (int c = 0; c < 3; ++c) {
                int64_t v = dstep[c] * offset + dstart[c];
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
