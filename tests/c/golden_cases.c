/* Every golden case through the C API of svin-core, checked bit for bit: reward, value and
 * policy maps (copied out and read per cell), Q values against the policy, the rollout path
 * and outcome, and the saturation count. The cases come from the flat case file embedded by
 * cases.S (svin-ffi/examples/c_cases.rs writes it from the files in weights/golden). Built for the
 * host (cc) and for the Cortex-M4F (arm-none-eabi-gcc, semihosting) by scripts/test-c-api.sh;
 * prints "N/N golden cases match (C API, <target>)" and exits 0 only if all match. On the
 * Cortex-M4F it also measures the stack of svin_plan and svin_rollout per workspace kind
 * (largest over the cases) and prints it on standard error. */
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "svin.h"

#ifndef SVIN_TARGET_NAME
#define SVIN_TARGET_NAME "host"
#endif

#define MAX_MODELS 8
#define MAX_CELLS (64 * 64)

extern const unsigned char svin_cases[];

/* One case record of the case file: 16 words, then the name. */
typedef struct {
    uint32_t model, backend, height, width, map_channels;
    uint32_t goal_row, goal_col, start_row, start_col, max_rollout;
    uint32_t outcome, saturations, path_len, goal_beyond, border_len, maps_from;
    char name[32];
} case_header;

#define MAX_CASES 256
#define INLINE 0xFFFFFFFFu

typedef struct {
    char name[32];
    svin_model model;
} model_entry;

static model_entry models[MAX_MODELS];
/* One workspace buffer, big enough for every kind, set up again when the kind changes. */
static uint64_t workspace[SVIN_WS_TERRAIN_SIZE / 8];
static uint32_t map_out[MAX_CELLS];
static uint8_t policy_out[MAX_CELLS];
static svin_cell path[SVIN_MAX_PATH];
/* Where each case's maps (and border values) are: inline, or shared with an earlier case. */
static const unsigned char *case_maps[MAX_CASES];

static uint32_t word_at(const unsigned char *p) {
    uint32_t w;
    memcpy(&w, p, 4);
    return w;
}

static size_t pad4(size_t n) { return (n + 3u) & ~(size_t)3u; }

#if defined(__arm__)
/* Stack of one call on the Cortex-M4F (no interrupts run in this test): paint() fills the
 * free stack below its caller with a pattern, the call runs, and the deepest overwritten
 * word gives the bytes used below the caller's stack pointer. */
#define PAINT_WORD 0xA5A5A5A5u
#define PAINT_WORDS 8192u /* 32 KiB, far below the 4 MiB of RAM the stack grows down in */
#define PAINT_GAP 64u     /* left alone below paint()'s stack pointer: its own frame */
static volatile uint32_t *painted_lo, *painted_hi;

static inline uintptr_t sp_now(void) {
    uintptr_t sp;
    __asm volatile("mov %0, sp" : "=r"(sp));
    return sp;
}

__attribute__((noinline)) static void paint(void) {
    painted_hi = (volatile uint32_t *)((sp_now() - PAINT_GAP) & ~(uintptr_t)3u);
    painted_lo = painted_hi - PAINT_WORDS;
    for (volatile uint32_t *p = painted_lo; p < painted_hi; p++) *p = PAINT_WORD;
}

/* Bytes used below `base` since paint(); 0 when the call overran the painted area. */
static uint32_t stack_used(uintptr_t base) {
    const volatile uint32_t *p = painted_lo;
    while (p < painted_hi && *p == PAINT_WORD) p++;
    return p == painted_lo ? 0 : (uint32_t)(base - (uintptr_t)p);
}

/* Largest stack per workspace kind (index = kind) of the plan and of the rollout. */
static uint32_t plan_stack[5], rollout_stack[5], stack_overrun;
#define STACK_BEGIN() \
    paint();          \
    const uintptr_t stack_base = sp_now()
#define STACK_END(table, kind)                                   \
    do {                                                         \
        const uint32_t used = stack_used(stack_base);            \
        stack_overrun |= used == 0;                              \
        if (used > (table)[kind]) (table)[kind] = used;          \
    } while (0)
#else
#define STACK_BEGIN() (void)0
#define STACK_END(table, kind) (void)0
#endif

static int fail(const case_header *c, const char *what, svin_status s) {
    printf("MISMATCH case %s: %s (%s)\n", c->name, what, svin_error_message((int32_t)s));
    return 0;
}

/* The greedy action per cell is the policy map's and the argmax of the cell's Q values. */
static int check_actions(const void *ws, const case_header *c) {
    for (uint32_t i = 0; i < c->height * c->width; i++) {
        svin_cell cell = {(uint16_t)(i / c->width), (uint16_t)(i % c->width)};
        uint8_t a = 0xFF, best = 0;
        svin_status s = svin_greedy_action(ws, cell, &a);
        if (s == SVIN_STATUS_OK && c->backend == 1) {
            svin_q_q16 q;
            s = svin_q_values_q16(ws, cell, &q);
            for (uint8_t k = 1; k < 9; k++)
                if (q.valid[k] && q.q[k] > q.q[best]) best = k;
        } else if (s == SVIN_STATUS_OK) {
            svin_q_f32 q;
            s = svin_q_values_f32(ws, cell, &q);
            for (uint8_t k = 1; k < 9; k++)
                if (q.valid[k] && q.q[k] > q.q[best]) best = k;
        }
        if (s != SVIN_STATUS_OK || a != best || a != policy_out[i])
            return fail(c, "greedy action", s);
    }
    return 1;
}

/* Copies a 32-bit map out and compares its bits with the expected words. */
static int check_map(const void *ws, const case_header *c, int value, const unsigned char *want) {
    const size_t n = (size_t)c->height * c->width;
    svin_status s;
    if (c->backend == 1)
        s = value ? svin_copy_value_map_q16(ws, (int32_t *)map_out, n)
                  : svin_copy_reward_map_q16(ws, (int32_t *)map_out, n);
    else
        s = value ? svin_copy_value_map_f32(ws, (float *)map_out, n)
                  : svin_copy_reward_map_f32(ws, (float *)map_out, n);
    if (s != SVIN_STATUS_OK || memcmp(map_out, want, 4 * n) != 0)
        return fail(c, value ? "value map" : "reward map", s);
    /* Per-cell reads must give the same bits as the copy. */
    for (size_t i = 0; i < n; i++) {
        svin_cell cell = {(uint16_t)(i / c->width), (uint16_t)(i % c->width)};
        uint32_t x = 0;
        if (c->backend == 1)
            s = value ? svin_value_q16(ws, cell, (int32_t *)&x) : svin_reward_q16(ws, cell, (int32_t *)&x);
        else
            s = value ? svin_value_f32(ws, cell, (float *)&x) : svin_reward_f32(ws, cell, (float *)&x);
        if (s != SVIN_STATUS_OK || x != map_out[i])
            return fail(c, value ? "value per cell" : "reward per cell", s);
    }
    return 1;
}

/* Bytes of a case's inline maps and border values (0 when shared). */
static size_t inline_bytes(const case_header *c) {
    const size_t n = (size_t)c->height * c->width;
    return c->maps_from == INLINE ? 4 * n * c->map_channels + 4 * (size_t)c->border_len : 0;
}

/* Plans one case and checks every output. `maps` points at the case's maps (then border
 * values), `p` at its expected outputs. */
static int run_case(void *ws, uint32_t kind, const case_header *c, const unsigned char *maps,
                    const unsigned char *p) {
    const size_t n = (size_t)c->height * c->width;
    const float *border = (const float *)(maps + 4 * n * c->map_channels);
    const unsigned char *reward = p;
    const unsigned char *value = reward + 4 * n;
    const unsigned char *policy = value + 4 * n;
    const unsigned char *want_path = policy + pad4(n);
    svin_map map = {(const float *)maps, n * c->map_channels, c->height, c->width};
    svin_cell goal = {(uint16_t)c->goal_row, (uint16_t)c->goal_col};
    svin_cell start = {(uint16_t)c->start_row, (uint16_t)c->start_col};
    svin_plan_report report;
    svin_rollout_result roll;
    svin_status s;
    (void)kind;
    STACK_BEGIN();
    if (c->border_len > 0)
        s = svin_plan_border(ws, &models[c->model].model, &map, border, c->border_len,
                             c->goal_beyond ? NULL : &goal, NULL, &report);
    else
        s = svin_plan(ws, &models[c->model].model, &map, goal, NULL, &report);
    STACK_END(plan_stack, kind);
    if (s != SVIN_STATUS_OK) return fail(c, "plan", s);
    if (report.saturations != c->saturations) return fail(c, "saturations", s);
    if (!check_map(ws, c, 0, reward) || !check_map(ws, c, 1, value)) return 0;
    s = svin_copy_policy_map(ws, policy_out, n);
    if (s != SVIN_STATUS_OK || memcmp(policy_out, policy, n) != 0) return fail(c, "policy map", s);
    if (!check_actions(ws, c)) return 0;
    {
        STACK_BEGIN();
        s = svin_rollout(ws, start, c->max_rollout, path, SVIN_MAX_PATH, &roll);
        STACK_END(rollout_stack, kind);
    }
    if (s != SVIN_STATUS_OK || roll.len != c->path_len || (uint32_t)roll.outcome != c->outcome)
        return fail(c, "rollout", s);
    for (size_t i = 0; i < roll.len; i++) {
        uint32_t w = word_at(want_path + 4 * i);
        if (path[i].row != (w & 0xFFFFu) || path[i].col != (w >> 16)) return fail(c, "path", s);
    }
    return 1;
}

/* Size of one case record after its header. */
static size_t case_bytes(const case_header *c) {
    const size_t n = (size_t)c->height * c->width;
    return inline_bytes(c) + 8 * n + pad4(n) + 4 * (size_t)c->path_len;
}

/* The smallest workspace kind the case's model and backend fit. */
static uint32_t kind_for(const case_header *c) {
    const svin_model *m = &models[c->model].model;
    if (svin_model_check_kind(m, SVIN_WORKSPACE_KIND_GRID_WORLD_F32) == SVIN_STATUS_OK)
        return c->backend == 1 ? SVIN_WORKSPACE_KIND_GRID_WORLD_Q16 : SVIN_WORKSPACE_KIND_GRID_WORLD_F32;
    return c->backend == 1 ? SVIN_WORKSPACE_KIND_TERRAIN_Q16 : SVIN_WORKSPACE_KIND_TERRAIN_F32;
}

int main(void) {
    const unsigned char *p = svin_cases;
    if (memcmp(p, "SVCC", 4) != 0 || word_at(p + 4) != 2) {
        printf("error: not a version-2 case file\n");
        return 1;
    }
    const uint32_t n_models = word_at(p + 8), n_cases = word_at(p + 12);
    p += 16;
    if (n_models > MAX_MODELS || n_cases > MAX_CASES) return 1;
    /* An unparsed model is refused, not used. */
    if (svin_model_info(&models[0].model, &(svin_model_config){0}) != SVIN_STATUS_BAD_MODEL) {
        printf("error: unparsed model accepted\n");
        return 1;
    }
    for (uint32_t i = 0; i < n_models; i++) {
        const uint32_t len = word_at(p + 32);
        memcpy(models[i].name, p, 32);
        /* Zero-copy: the model points into the embedded file for the whole run. */
        svin_status s = svin_model_parse(&models[i].model, p + 36, len);
        if (s != SVIN_STATUS_OK) {
            printf("error: model %s: %s\n", models[i].name, svin_error_message((int32_t)s));
            return 1;
        }
        p += 36 + pad4(len);
    }
    uint32_t matched = 0, kind = 0;
    for (uint32_t i = 0; i < n_cases; i++) {
        case_header c;
        memcpy(&c, p, sizeof c);
        p += sizeof c;
        if (c.model >= n_models) return 1;
        if (c.maps_from != INLINE && c.maps_from >= i) return 1;
        case_maps[i] = c.maps_from == INLINE ? p : case_maps[c.maps_from];
        if (kind_for(&c) != kind) {
            kind = kind_for(&c);
            svin_status s = svin_workspace_init(workspace, sizeof workspace, kind);
            if (s != SVIN_STATUS_OK) {
                printf("error: workspace: %s\n", svin_error_message((int32_t)s));
                return 1;
            }
        }
        matched += (uint32_t)run_case(workspace, kind, &c, case_maps[i], p + inline_bytes(&c));
        p += case_bytes(&c);
    }
    printf("%u/%u golden cases match (C API, %s)\n", (unsigned)matched, (unsigned)n_cases,
           SVIN_TARGET_NAME);
#if defined(__arm__)
    static const char *const kinds[5] = {"", "GRID_WORLD_F32", "GRID_WORLD_Q16", "TERRAIN_F32",
                                         "TERRAIN_Q16"};
    for (uint32_t k = 1; k < 5; k++)
        fprintf(stderr, "stack (C API, %s, painted, largest case): %s svin_plan %u B, "
                "svin_rollout %u B\n", SVIN_TARGET_NAME, kinds[k], (unsigned)plan_stack[k],
                (unsigned)rollout_stack[k]);
    if (stack_overrun) {
        printf("error: a call used more stack than the %u B painted\n", 4u * PAINT_WORDS);
        return 1;
    }
#endif
    return matched == n_cases && n_cases > 0 ? 0 : 1;
}
