/* A complete C program on svin-ffi: the shipped terrain model embedded in flash, one 64x64
 * terrain tile computed here, a Q16.16 plan in a static workspace, the route and the plan
 * report printed. scripts/test-c-api.sh builds and runs it on the host and on the
 * Cortex-M4F (QEMU) and checks both print the same.
 *
 * Build (host; for the Cortex-M4F see scripts/test-c-api.sh):
 *   cargo rustc -p svin-ffi --lib --profile c-lib --crate-type staticlib
 *   cc -std=c11 -O2 examples/bin2c.c -o bin2c
 *   ./bin2c weights/terrain-svin.svin terrain_model terrain_model.c
 *   cc -std=c11 -O2 -Iinclude examples/plan.c terrain_model.c target/c-lib/libsvin_ffi.a \
 *      -lpthread -ldl -lm -o plan
 *
 * The model: bin2c turns weights/terrain-svin.svin into `const uint8_t` C source, so it is
 * plain read-only data any toolchain puts in flash. svin_model_parse does not copy it: the
 * parsed model points into it, so it must stay there unchanged (it is const, it does).
 *
 * Memory: everything is static and sized by the header: the workspace (SVIN_WS_TERRAIN_SIZE,
 * aligned to SVIN_ALIGN with _Alignas, as a uint64_t array is not 8-aligned on every ABI),
 * the parsed model (SVIN_MODEL_SIZE), the map layers (2 x 64 x 64 floats) and the route
 * (SVIN_MAX_PATH cells): 122 264 B, plus the stack the header states per workspace kind,
 * within a 128 KiB flight RAM budget (scripts/test-c-api.sh prints this firmware's .bss,
 * newlib's included). No heap. Every call returns a svin_status;
 * any code but SVIN_STATUS_OK is printed with svin_error_message and ends the program.
 *
 * The tile is computed with +, -, *, / and sqrtf only (IEEE-754 rounds each exactly), so it
 * has the same bits on every target, and so do the plan and the route. Build it in ISO C
 * mode (-std=c11): GCC's GNU modes contract a * b + c into one fused multiply-add where the
 * FPU has one (the Cortex-M4F does), which rounds differently. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>

#include "svin.h"

/* ---- the core (the README shows it): parse once at boot, then plan each new map ---- */

extern const uint8_t terrain_model[]; /* weights/terrain-svin.svin, by examples/bin2c.c */
extern const size_t terrain_model_len;
_Alignas(SVIN_ALIGN) static svin_model model; /* points into terrain_model */
_Alignas(SVIN_ALIGN) static uint8_t workspace[SVIN_WS_TERRAIN_SIZE];
static int ok(svin_status s, const char *call) { /* 1 if OK, else prints why not */
    if (s != SVIN_STATUS_OK) printf("%s: %s (status %d)\n", call, svin_error_message(s), (int)s);
    return s == SVIN_STATUS_OK;
}
static int planner_init(void) { /* at boot: parse (validates) the model, set up the workspace */
    const uint32_t kind = SVIN_WORKSPACE_KIND_TERRAIN_Q16;
    return ok(svin_model_parse(&model, terrain_model, terrain_model_len), "svin_model_parse") &&
           ok(svin_model_check_kind(&model, kind), "svin_model_check_kind") &&
           ok(svin_workspace_init(workspace, sizeof workspace, kind), "svin_workspace_init");
}
/* One plan on layers[(ch * 64 + row) * 64 + col]: image 0..1, elevation - mean in 10 m. */
static int plan_route(const float *layers, svin_cell goal, svin_cell start,
                      svin_plan_report *report, svin_cell path[SVIN_MAX_PATH],
                      svin_rollout_result *route) {
    const svin_map map = {layers, 2 * 64 * 64, 64, 64};
    return ok(svin_plan(workspace, &model, &map, goal, NULL, report), "svin_plan") &&
           ok(svin_rollout(workspace, start, SVIN_MAX_PATH, path, SVIN_MAX_PATH, route),
              "svin_rollout");
}
/* ---- end of the core ---- */

/* ---- a synthetic terrain tile ----------------------------------------------------------- */

#define H 64
#define W 64
#define CHANNELS 2 /* the terrain model's map layers: orbital image, elevation */

static float layers[CHANNELS * H * W];
static float *const height_m = layers + H * W; /* channel 1, in metres until made relative */

/* A deterministic hash of a cell in 0..1: texture without a random number generator. */
static float hash01(int r, int c) {
    uint32_t x = (uint32_t)r * 73856093u ^ (uint32_t)c * 19349663u ^ 0x9E3779B9u;
    x ^= x >> 16;
    x *= 0x7FEB352Du;
    x ^= x >> 15;
    return (float)(x >> 8) / 16777216.0f;
}

/* A crater of radius `radius` cells and depth `depth` m: a bowl and a raised rim. */
static float crater(int r, int c, int cr, int cc, float radius, float depth) {
    const float d2 = (float)((r - cr) * (r - cr) + (c - cc) * (c - cc)) / (radius * radius);
    const float rim = (d2 - 1.0f) / 0.6f;
    float h = d2 < 1.0f ? depth * (d2 - 1.0f) : 0.0f;
    if (rim > -1.0f && rim < 1.0f) h += 0.35f * depth * (1.0f - rim * rim);
    return h;
}

/* Fills `layers` as the terrain models read them: channel 0 the orbital image in 0..1
 * (hillshade, sun from the west-north-west 35 degrees high, times albedo), channel 1 the
 * elevation relative to the tile mean in units of `elevation_unit_m` (the model file states
 * it: 10 m for the shipped terrain models). The tile's cells are 1 m. */
static void make_tile(float elevation_unit_m) {
    float mean = 0.0f;
    for (int r = 0; r < H; r++)
        for (int c = 0; c < W; c++) {
            float h = 0.03f * (float)c - 0.02f * (float)r + 0.08f * hash01(r, c);
            h += crater(r, c, 22, 24, 10.0f, 3.0f) + crater(r, c, 42, 42, 7.0f, 2.2f) +
                 crater(r, c, 12, 50, 5.0f, 1.5f) + crater(r, c, 50, 14, 4.0f, 1.2f);
            height_m[r * W + c] = h;
            mean += h;
        }
    mean /= (float)(H * W);
    const float sun_e = -0.757f, sun_n = 0.313f, sun_up = 0.574f; /* unit vector */
    for (int r = 0; r < H; r++)
        for (int c = 0; c < W; c++) {
            const int cl = c > 0 ? c - 1 : c, cr = c < W - 1 ? c + 1 : c;
            const int ru = r > 0 ? r - 1 : r, rd = r < H - 1 ? r + 1 : r;
            const float gx = (height_m[r * W + cr] - height_m[r * W + cl]) / (float)(cr - cl);
            const float gn = (height_m[ru * W + c] - height_m[rd * W + c]) / (float)(rd - ru);
            float shade = (sun_up - gx * sun_e - gn * sun_n) / sqrtf(1.0f + gx * gx + gn * gn);
            if (shade < 0.0f) shade = 0.0f;
            float v = (0.42f + 0.10f * hash01(c, r)) * shade / sun_up;
            v = v < 0.0f ? 0.0f : v > 1.0f ? 1.0f : v;
            layers[r * W + c] = (float)(int)(v * 255.0f + 0.5f) / 255.0f; /* 8-bit image */
        }
    for (int i = 0; i < H * W; i++) height_m[i] = (height_m[i] - mean) / elevation_unit_m;
}

/* ---- main: version check, boot, plan, print ------------------------------------------- */

static svin_cell path[SVIN_MAX_PATH];

/* Prints a raw Q16.16 value as a decimal with 4 places (integer arithmetic only). */
static void print_q16(const char *what, int32_t raw) {
    const int64_t a = raw < 0 ? -(int64_t)raw : raw;
    printf("%s %s%ld.%04ld (raw %ld)\n", what, raw < 0 ? "-" : "", (long)(a >> 16),
           (long)(((a & 0xFFFF) * 10000) >> 16), (long)raw);
}

int main(void) {
    const svin_version_info v = svin_version();
    printf("svin %s: model format %u, arithmetic contract %u\n", v.text, (unsigned)v.model_format,
           (unsigned)v.contract);
    if (v.major != SVIN_VERSION_MAJOR || v.contract != SVIN_CONTRACT_VERSION) {
        printf("the library is not the one include/svin.h describes\n");
        return 1;
    }
    if (!planner_init()) return 1;
    svin_model_config cfg;
    if (!ok(svin_model_info(&model, &cfg), "svin_model_info")) return 1;
    printf("model: %ux%u grid, %u map layers, k = %u\n", (unsigned)cfg.grid_height,
           (unsigned)cfg.grid_width, (unsigned)cfg.map_channels, (unsigned)cfg.iterations);
    /* The model file says what its layers mean: this tile is 1 m cells, image then elevation. */
    if (cfg.map_channels != CHANNELS || cfg.cell_size_m != 1.0f ||
        cfg.map_channel_kinds[0] != SVIN_MAP_CHANNEL_ORBITAL_IMAGE ||
        cfg.map_channel_kinds[1] != SVIN_MAP_CHANNEL_ELEVATION || !(cfg.elevation_unit_m > 0.0f)) {
        printf("the model wants %u map layers of other kinds or %g m cells: not this tile\n",
               (unsigned)cfg.map_channels, (double)cfg.cell_size_m);
        return 1;
    }
    printf("inputs: %g m cells, image 0..1, elevation (m - tile mean) / %g m\n",
           (double)cfg.cell_size_m, (double)cfg.elevation_unit_m);
    make_tile(cfg.elevation_unit_m);
    const svin_cell start = {58, 4}, goal = {6, 58};
    svin_plan_report report;
    svin_rollout_result route;
    if (!plan_route(layers, goal, start, &report, path, &route)) return 1;
    printf("plan: %u value-iteration updates, early stop %s, %u Q16.16 saturations\n",
           (unsigned)report.iterations, report.early_stopped ? "yes" : "no",
           (unsigned)report.saturations);
    int32_t v_start, v_goal;
    if (!ok(svin_value_q16(workspace, start, &v_start), "svin_value_q16") ||
        !ok(svin_value_q16(workspace, goal, &v_goal), "svin_value_q16"))
        return 1;
    print_q16("value at start:", v_start);
    print_q16("value at goal: ", v_goal);
    static const char *const outcomes[] = {"reached", "loop", "blocked", "max length", "exited"};
    /* %lu, not %zu: newlib built without C99 formats (Debian's arm-none-eabi) misprints %zu. */
    printf("route (%u,%u) -> (%u,%u): %lu cells, %s\n", start.row, start.col, goal.row, goal.col,
           (unsigned long)route.len, (unsigned)route.outcome < 5 ? outcomes[route.outcome] : "?");
    for (size_t i = 0; i < route.len; i++)
        printf("%s(%u,%u)", i % 10 ? " " : i ? "\n  " : "  ", path[i].row, path[i].col);
    printf("\n");
    return route.outcome == SVIN_OUTCOME_REACHED ? 0 : 2;
}
