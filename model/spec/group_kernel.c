/* One round of the palette's grouping of equal rows, compiled: the fast path of
 * _group_round in gbump.model.spec.palette, which it equals element for element
 * (tests/test_power_table_palette.py).
 *
 * The NumPy round hashes each row of three uint64 words to one of `slots` slots
 * (a power of two), lets the last row written to a slot represent it, marks the
 * rows equal to their representative, numbers the representatives that are
 * equal to themselves in row order, and gives each marked row its
 * representative's number. NumPy makes a dozen passes over the rows and five
 * random gathers; here it is one pass for the slots and three more, two of them
 * through the table, which fetch the slots of rows ahead while they work: the
 * same hash, the same slots, the same last writer, the same numbers. Unsigned
 * arithmetic wraps as NumPy's uint64 does. */

#include <stdint.h>

struct gbump_group_round {
    int64_t n;              /* rows */
    int64_t slots;          /* a power of two */
    uint64_t salt;
    const uint64_t *rows;   /* n x 3 */
    int64_t *owner;         /* slots: scratch */
    int64_t *group;         /* out, n: the row's group, or -1 when it differs from its representative */
    int64_t *first;         /* out, n: the groups' representatives, in row order */
    int64_t groups;         /* out: how many */
};

static uint64_t slot_of(const uint64_t *row, uint64_t salt, uint64_t mask) {
    uint64_t key = (row[0] + salt) * 0x9E3779B97F4A7C15ull;
    key ^= (key >> 29) ^ (row[1] * 0xBF58476D1CE4E5B9ull);
    key ^= (key >> 31) ^ (row[2] * 0x94D049BB133111EBull);
    key ^= key >> 32;
    return key & mask;
}

/* Rows ahead whose table slot is fetched while this one's is used: the table is far larger than
 * the caches, and each row's slot is a random one, so the passes wait on the memory's latency
 * unless several fetches are under way at once. */
#define AHEAD 16

int gbump_group_round(struct gbump_group_round *g) {
    const uint64_t mask = (uint64_t)g->slots - 1;
    const uint64_t *rows = g->rows;
    int64_t *group = g->group, *owner = g->owner;
    const int64_t n = g->n;
    /* The first pass keeps each row's slot in `group`, which the second pass overwrites. */
    for (int64_t i = 0; i < n; ++i) group[i] = (int64_t)slot_of(rows + 3 * i, g->salt, mask);
    for (int64_t i = 0; i < n; ++i) {
        if (i + AHEAD < n) __builtin_prefetch(owner + group[i + AHEAD], 1);
        owner[group[i]] = i;
    }
    /* A representative equal to itself gets the next number: its row comes first in its
     * group. Every other row keeps its representative's index, as -2 - index, for the last pass. */
    int64_t groups = 0;
    for (int64_t i = 0; i < n; ++i) {
        if (i + AHEAD < n) __builtin_prefetch(owner + group[i + AHEAD], 0);
        const int64_t rep = owner[group[i]];
        if (rep == i) {
            g->first[groups] = i;
            group[i] = groups++;
        } else {
            group[i] = -2 - rep;
        }
    }
    for (int64_t i = 0; i < n; ++i) {
        if (i + AHEAD < n && group[i + AHEAD] < 0) {
            const int64_t ahead = -2 - group[i + AHEAD];
            __builtin_prefetch(rows + 3 * ahead, 0);
            __builtin_prefetch(group + ahead, 0);
        }
        if (group[i] < 0) {
            const int64_t rep = -2 - group[i];
            const uint64_t *row = rows + 3 * i, *other = rows + 3 * rep;
            group[i] = (other[0] == row[0] && other[1] == row[1] && other[2] == row[2]) ? group[rep] : -1;
        }
    }
    g->groups = groups;
    return 0;
}
