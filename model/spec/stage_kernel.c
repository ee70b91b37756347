/* The fixed fragment stage, one fragment at a time: a compiled fast path.
 *
 * gbump_stage() computes the colours that fragment_stage_fixed
 * (model/spec/fragment.py, the specification) computes, bit for bit; the
 * tests compare the two on random streams of many configurations and on
 * every built-in scene. Each step below names the specification's function
 * it repeats. The specification's arithmetic is int64 with arithmetic right
 * shifts; this file is built with -fwrapv, so signed arithmetic wraps as
 * NumPy's does, and GCC and Clang shift signed values arithmetically.
 *
 * Records are read where they lie, in the NumPy structured arrays: the
 * caller gives each field's byte offset and the record's stride, and the
 * field types are those of model/spec/record_fields.py (checked by the
 * caller before the call).
 */

#include <stdint.h>

typedef struct {
    /* The configuration's facts (model/config.py). */
    int64_t n_lights, diffuse, specular, palette_mode, skip_unperturbed, unit_switch, order_dts;
    int64_t normal_bits, light_bits, vector_bits, normal_top, interp_frac_bits;
    int64_t diffuse_shift, intensity_one;        /* dot_frac_bits_of("diffuse") - f; 1 << f */
    int64_t dot_frac_bits, entries, weight_frac, log_addressing, mantissa_bits, octaves;
    int64_t near_shift, mix_shift;               /* f - d + 1; d - 1 + w - f */
    int64_t frac_bits, color_max, color_bits;
    /* Fragments: records of `frag_stride` bytes; offsets of the fields, -1 where absent. */
    int64_t n, frag_stride;
    int64_t at_triangle, at_gouraud, at_texel, at_normal, at_index, at_bary, at_diffuse_off, at_specular_off;
    const char *frags;
    /* Triangles (bump states). */
    int64_t tri_stride, at_enable, at_power_table, at_palette;   /* at_palette -1: one palette */
    int64_t at_light, at_light_vertex, at_half, at_half_vertex, at_diffuse_color, at_specular_color;
    const char *tris;
    /* Palettes (P, entries, 3) and power tables (P, entries), int64. */
    int64_t palette_entries;
    const int64_t *palette, *tables;
    uint16_t *out;                               /* (n, 3) */
} GbumpStage;

#define FIELD(type, base, offset) ((const type *)((base) + (offset)))

static inline int64_t round_shift(int64_t x, int64_t shift) {       /* fixedpoint.round_shift */
    return shift <= 0 ? x << -shift : (x + ((int64_t)1 << (shift - 1))) >> shift;
}

static inline int64_t shift_by(int64_t x, int64_t shift) {          /* fragment._shift */
    return shift >= 0 ? x >> shift : x << -shift;
}

static inline int64_t mul_unorm(int64_t a, int64_t b, int64_t bits) {  /* fixedpoint.mul_unorm */
    int64_t t = a * b + ((int64_t)1 << (bits - 1));
    return (t + (t >> bits)) >> bits;
}

static inline int64_t min64(int64_t a, int64_t b) { return a < b ? a : b; }
static inline int64_t max64(int64_t a, int64_t b) { return a > b ? a : b; }

/* fragment.dot_value: the raw product rescaled by two shifted adds. */
static inline int64_t dot_value(int64_t dot, int64_t normal_bits, int64_t vb) {
    return dot + (dot >> (normal_bits - 1)) + (dot >> (vb - 1));
}

/* fragment.log_position. */
static int64_t log_position(const GbumpStage *s, int64_t y) {
    const int64_t m = s->mantissa_bits, w = s->weight_frac;
    const int64_t base = s->dot_frac_bits - s->octaves + 1;
    int64_t octave = 0, below = shift_by(y, base - m - w - 1);
    for (int64_t e = 1; e <= s->octaves; ++e) {
        const int64_t lead = base + e - 1;
        if (y >= ((int64_t)1 << lead)) {
            octave = e;
            below = shift_by(y - ((int64_t)1 << lead), lead - m - w - 1);
        }
    }
    return ((octave << (m + w + 1)) + below + 1) >> 1;
}

/* fragment.slot_vector: the triangle's vector, or interpolate_vector of its vertices' by the weights. */
static inline void slot_vector(const GbumpStage *s, const char *tri, int64_t at, int64_t at_vertex, int64_t i,
                               const uint32_t *bary, int64_t v[3]) {
    if (at_vertex >= 0) {
        const int32_t *vv = FIELD(int32_t, tri, at_vertex) + i * 9;   /* (vertex, component) */
        for (int c = 0; c < 3; ++c) {
            const int64_t acc = vv[c] * (int64_t)bary[0] + vv[3 + c] * (int64_t)bary[1] + vv[6 + c] * (int64_t)bary[2];
            v[c] = (acc + ((int64_t)1 << (s->interp_frac_bits - 1))) >> s->interp_frac_bits;
        }
    } else {
        const int32_t *vv = FIELD(int32_t, tri, at) + i * 3;
        v[0] = vv[0]; v[1] = vv[1]; v[2] = vv[2];
    }
}

/* fragment.power_address then specular_intensity. */
static inline int64_t specular(const GbumpStage *s, int64_t dot, const int64_t *table) {
    const int64_t w = s->weight_frac, last = (s->entries - 1) << w;
    const int64_t x = max64(dot_value(dot, s->normal_bits, s->vector_bits), 0);
    int64_t addr;
    if (s->log_addressing) {
        const int64_t one = (int64_t)1 << s->dot_frac_bits;
        addr = log_position(s, one - min64(x, one));
    } else {
        addr = round_shift(x * (s->entries - 1), s->dot_frac_bits - w);
    }
    addr = min64(addr, last);
    if (w == 0) return table[addr] << s->near_shift;
    const int64_t j = addr >> w;
    const int64_t entry = table[j], following = table[min64(j + 1, s->entries - 1)];
    const int64_t mixed = (entry << w) + (addr & (((int64_t)1 << w) - 1)) * (following - entry);
    return round_shift(mixed, s->mix_shift);
}

int gbump_stage(const GbumpStage *stage) {
    /* A copy the compiler knows no store reaches, so that it keeps the facts in registers. */
    const GbumpStage copy = *stage, *s = &copy;
    const int64_t f = s->frac_bits, cmax = s->color_max;
    for (int64_t k = 0; k < s->n; ++k) {
        const char *rec = s->frags + k * s->frag_stride;
        const int64_t t = *FIELD(int32_t, rec, s->at_triangle);
        const char *tri = s->tris + t * s->tri_stride;
        /* fetch_normals */
        int64_t n[3];
        if (s->palette_mode) {
            const int64_t p = s->at_palette >= 0 ? *FIELD(int32_t, tri, s->at_palette) : 0;
            const int64_t *e = s->palette + (p * s->palette_entries + *FIELD(uint16_t, rec, s->at_index)) * 3;
            n[0] = e[0]; n[1] = e[1]; n[2] = e[2];
        } else {
            const int32_t *e = FIELD(int32_t, rec, s->at_normal);
            n[0] = e[0]; n[1] = e[1]; n[2] = e[2];
        }
        /* passes_unlit: unperturbed (skip_unperturbed), or every unit switched off (unit_switch). */
        const int off_d = s->at_diffuse_off >= 0 && *FIELD(uint8_t, rec, s->at_diffuse_off) != 0;
        const int off_s = s->at_specular_off >= 0 && *FIELD(uint8_t, rec, s->at_specular_off) != 0;
        int skip = s->skip_unperturbed && n[0] == 0 && n[1] == 0 && n[2] == s->normal_top;
        if (s->unit_switch && (!s->diffuse || off_d) && (!s->specular || off_s)) skip = 1;
        int64_t acc_d[3] = {0, 0, 0}, acc_s[3] = {0, 0, 0};
        const int64_t enable = skip ? 0 : *FIELD(uint16_t, tri, s->at_enable);
        const uint32_t *bary = s->at_bary >= 0 ? FIELD(uint32_t, rec, s->at_bary) : 0;
        const int64_t *table = s->tables + (int64_t)*FIELD(int32_t, tri, s->at_power_table) * s->entries;
        for (int64_t i = 0; i < s->n_lights; ++i) {
            if (!((enable >> i) & 1)) continue;          /* a disabled slot adds 0 */
            int64_t v[3];
            if (s->diffuse && !off_d) {                  /* diffuse_intensity */
                slot_vector(s, tri, s->at_light, s->at_light_vertex, i, bary, v);
                const int64_t dot = n[0] * v[0] + n[1] * v[1] + n[2] * v[2];
                const int64_t fd = min64(round_shift(max64(dot_value(dot, s->normal_bits, s->light_bits), 0),
                                                     s->diffuse_shift), s->intensity_one);
                const uint16_t *col = FIELD(uint16_t, tri, s->at_diffuse_color) + i * 3;
                for (int c = 0; c < 3; ++c) acc_d[c] += fd * col[c];
            }
            if (s->specular && !off_s) {
                slot_vector(s, tri, s->at_half, s->at_half_vertex, i, bary, v);
                const int64_t fs = specular(s, n[0] * v[0] + n[1] * v[1] + n[2] * v[2], table);
                const uint16_t *col = FIELD(uint16_t, tri, s->at_specular_color) + i * 3;
                for (int c = 0; c < 3; ++c) acc_s[c] += fs * col[c];
            }
        }
        /* combine_fixed */
        const uint16_t *g = FIELD(uint16_t, rec, s->at_gouraud), *tx = FIELD(uint16_t, rec, s->at_texel);
        for (int c = 0; c < 3; ++c) {
            int64_t out;
            if (s->order_dts) {
                const int64_t lit = min64(round_shift(((int64_t)g[c] << f) + acc_d[c], f), cmax);
                out = round_shift((mul_unorm(lit, tx[c], s->color_bits) << f) + acc_s[c], f);
            } else {
                const int64_t lit = round_shift(((int64_t)g[c] << f) + acc_d[c] + acc_s[c], f);
                out = mul_unorm(min64(lit, cmax), tx[c], s->color_bits);
            }
            s->out[k * 3 + c] = (uint16_t)min64(out, cmax);
        }
    }
    return 0;
}
