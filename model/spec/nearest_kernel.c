/* The palette's nearest-entry search, compiled: the fast path of _nearest_by_cells in
 * gbump.model.spec.palette (the specification, whose docstring gives the argument).
 *
 * The same cells of nearby points (larger ones: the caller's grid holds about
 * _COMPILED_CELL_POINTS points a cell where NumPy's holds _CELL_POINTS), the
 * same rule for a cell's candidates (the entries that can be a point's best
 * there, within a margin), and per point the best candidate and its lead over
 * the next. Any cells give the same best entries where a lead is trusted and
 * the same near-ties: an entry within the margin of a point's best is a
 * candidate of the point's cell, whatever its size. NumPy makes a dozen
 * passes over the points and gathers each point's candidates into arrays;
 * here each point is read once for its cell, once for the cell's spread and
 * once for its candidates. The dot products may round otherwise than NumPy's (by 1e-16),
 * far inside the margins: the caller trusts a best entry only where its lead
 * exceeds _SAFE_LEAD, and weighs the other points with every entry
 * (tests/test_power_table_palette.py holds the palettes equal). The dot
 * product with a point's best entry is summed as _dot_rows sums it, (x + z) + y:
 * it is that function's, bit for bit. */

#include <math.h>
#include <stdint.h>
#include <stdlib.h>

struct gbump_nearest {
    int64_t n;               /* points */
    const double *points;    /* n x 3, unit */
    int64_t entries;         /* palette entries */
    const double *centres;   /* entries x 3 */
    const double *apart;     /* entries x entries: |b - c| */
    int64_t grid;            /* cells a side of each of the two grids (z >= 0, z < 0) */
    double margin;           /* _CELL_MARGIN */
    int64_t *best;           /* out, n */
    double *lead;            /* out, n: inf where the cell has one candidate */
    double *dot;             /* out, n: the dot product with the best entry */
    int32_t *cell;           /* scratch, n */
};

static double dot(const double *p, const double *c) {
    return (p[0] * c[0] + p[2] * c[2]) + p[1] * c[1];
}

static int64_t cell_of(const double *p, int64_t g) {
    const double half = (double)g / 2;
    int64_t ix = (int64_t)((p[0] + 1.0) * half), iy = (int64_t)((p[1] + 1.0) * half);
    ix = ix < 0 ? 0 : ix > g - 1 ? g - 1 : ix;
    iy = iy < 0 ? 0 : iy > g - 1 ? g - 1 : iy;
    return (ix * g + iy) * 2 + (p[2] < 0);
}

int gbump_nearest(struct gbump_nearest *s) {
    const int64_t n = s->n, P = s->entries, g = s->grid, cells = 2 * g * g;
    int64_t *member = malloc(sizeof(int64_t) * cells);
    double *spread = calloc((size_t)cells, sizeof(double));
    int64_t *start = malloc(sizeof(int64_t) * (cells + 1));
    double *dots = malloc(sizeof(double) * P);
    int64_t capacity = cells * 4 + P, used = 0;
    int32_t *candidates = malloc(sizeof(int32_t) * capacity);
    int status = 1;
    if (!member || !spread || !start || !dots || !candidates) goto done;
    for (int64_t c = 0; c < cells; ++c) member[c] = -1;
    for (int64_t i = 0; i < n; ++i) {
        const int64_t c = cell_of(s->points + 3 * i, g);
        s->cell[i] = (int32_t)c;
        member[c] = i;   /* the last point of a cell stands for it */
    }
    for (int64_t i = 0; i < n; ++i) {
        const double *p = s->points + 3 * i, *m = s->points + 3 * member[s->cell[i]];
        const double dx = p[0] - m[0], dy = p[1] - m[1], dz = p[2] - m[2];
        const double r = sqrt((dx * dx + dy * dy) + dz * dz);
        if (r > spread[s->cell[i]]) spread[s->cell[i]] = r;
    }
    for (int64_t c = 0; c < cells; ++c) {
        start[c] = used;
        if (member[c] < 0) continue;
        const double *m = s->points + 3 * member[c];
        int64_t top = 0;
        for (int64_t e = 0; e < P; ++e) {
            dots[e] = dot(m, s->centres + 3 * e);
            if (dots[e] > dots[top]) top = e;
        }
        if (used + P > capacity) {
            capacity = 2 * capacity + P;
            int32_t *grown = realloc(candidates, sizeof(int32_t) * capacity);
            if (!grown) goto done;
            candidates = grown;
        }
        for (int64_t e = 0; e < P; ++e)
            if (dots[top] - dots[e] <= spread[c] * s->apart[top * P + e] + s->margin) candidates[used++] = (int32_t)e;
    }
    start[cells] = used;
    for (int64_t i = 0; i < n; ++i) {
        const double *p = s->points + 3 * i;
        const int64_t c = s->cell[i], a = start[c], b = start[c + 1];
        int64_t best = candidates[a];
        double first = dot(p, s->centres + 3 * best), second = -INFINITY;
        for (int64_t k = a + 1; k < b; ++k) {
            const double v = dot(p, s->centres + 3 * (int64_t)candidates[k]);
            if (v > first) {
                second = first;
                first = v;
                best = candidates[k];
            } else if (v > second) {
                second = v;
            }
        }
        s->best[i] = best;
        s->lead[i] = first - second;   /* inf where the cell has one candidate */
        s->dot[i] = first;
    }
    status = 0;
done:
    free(member);
    free(spread);
    free(start);
    free(dots);
    free(candidates);
    return status;
}
