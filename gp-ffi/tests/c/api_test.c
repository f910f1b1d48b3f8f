/* Exercises every entry point of libgpbrdf, good input and bad. Driven by tests/c_api.rs, which
 * makes the files named on the command line:
 *   api_test MODEL TRUNCATED WRONG_VERSION VECTORS BAKE_OUT [quick]
 * VECTORS: u32 material count, then per material u32 K and K records of 9 floats
 * (wi, wo, expected rgb): bins of that training material, evaluated at the bin centres.
 * Prints "N passed, M failed" and exits non-zero on any failure. */
#include "gpbrdf.h"

#include <float.h>
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int passed, failed;
/* "quick" (under valgrind): fewer pairs, and sampling with nearest lookups only. */
static int quick;

#define CHECK(cond, ...)                                                        \
    do {                                                                        \
        if (cond) {                                                             \
            passed++;                                                           \
        } else {                                                                \
            failed++;                                                           \
            fprintf(stderr, "FAIL %s:%d: %s: ", __FILE__, __LINE__, #cond);    \
            fprintf(stderr, __VA_ARGS__);                                       \
            fprintf(stderr, " (last error: %s)\n", gpb_last_error_message());   \
        }                                                                       \
    } while (0)

static unsigned char *read_file(const char *path, size_t *len) {
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    fseek(f, 0, SEEK_END);
    long size = ftell(f);
    fseek(f, 0, SEEK_SET);
    unsigned char *buf = malloc(size > 0 ? (size_t)size : 1);
    if (buf && fread(buf, 1, (size_t)size, f) != (size_t)size) {
        free(buf);
        buf = NULL;
    }
    fclose(f);
    *len = (size_t)size;
    return buf;
}

static int close_enough(float got, float want) {
    float tol = 1e-6f * fabsf(want);
    if (tol < FLT_MIN) tol = FLT_MIN; /* values below f32's normal range are flushed */
    return fabsf(got - want) <= tol;
}

static void null_pointers(const char *model_path) {
    GpbModel *model = NULL;
    GpbMaterial *material = NULL;
    float v[16] = {0}, wi[3] = {0, 0, 1}, wo[3] = {0, 0, 1}, rgb[3] = {1, 1, 1};
    CHECK(gpb_model_open(NULL, &model) == GPB_NULL_POINTER, "open(NULL)");
    CHECK(strlen(gpb_last_error_message()) > 0, "a failure leaves a message");
    CHECK(gpb_model_open(model_path, NULL) == GPB_NULL_POINTER, "open(out NULL)");
    CHECK(gpb_model_from_bytes(NULL, 10, &model) == GPB_NULL_POINTER, "from_bytes(NULL)");
    CHECK(gpb_model_from_bytes((const uint8_t *)"x", 1, NULL) == GPB_NULL_POINTER, "from_bytes(out NULL)");
    CHECK(model == NULL, "no model was published");
    CHECK(gpb_model_latent_dim(NULL) == 0, "latent_dim(NULL)");
    CHECK(gpb_model_material_count(NULL) == 0, "material_count(NULL)");
    CHECK(gpb_model_material_name(NULL, 0) == NULL, "material_name(NULL)");
    CHECK(gpb_model_latent_point(NULL, 0, v, 2) == GPB_NULL_POINTER, "latent_point(NULL)");
    CHECK(gpb_material_new(NULL, v, 2, NULL, &material) == GPB_NULL_POINTER, "material_new(NULL model)");
    gpb_model_free(NULL);
    gpb_material_free(NULL);
    gpb_material_eval(NULL, wi, wo, rgb);
    CHECK(rgb[0] == 0 && rgb[1] == 0 && rgb[2] == 0, "eval(NULL material) gives 0");
    gpb_material_eval(NULL, NULL, NULL, NULL); /* must not crash */
    CHECK(gpb_material_eval_batch(NULL, 1, wi, wo, rgb) == GPB_NULL_POINTER, "eval_batch(NULL)");
    CHECK(gpb_material_bake(NULL, "x.binary") == GPB_NULL_POINTER, "bake(NULL)");
    CHECK(gpb_material_row_count(NULL) == 0, "row_count(NULL)");
    CHECK(gpb_material_error_bound(NULL) == 0.0, "error_bound(NULL)");
}

static void bad_files(const char *truncated, const char *wrong_version) {
    GpbModel *model = NULL;
    CHECK(gpb_model_open("/nonexistent/model.gpb", &model) == GPB_IO, "missing file");
    CHECK(strstr(gpb_last_error_message(), "/nonexistent/model.gpb") != NULL, "message names the file");
    CHECK(gpb_model_open(truncated, &model) == GPB_FORMAT, "truncated model");
    CHECK(strstr(gpb_last_error_message(), "truncated") != NULL, "says truncated: %s", gpb_last_error_message());
    CHECK(gpb_model_open(wrong_version, &model) == GPB_VERSION, "wrong version");
    CHECK(strstr(gpb_last_error_message(), "version") != NULL, "says version");
    CHECK(gpb_model_from_bytes((const uint8_t *)"GPBMODEL", 8, &model) == GPB_FORMAT, "8 bytes");
    CHECK(model == NULL, "no model was published");
}

static void bad_materials(GpbModel *model, uint32_t dim) {
    GpbMaterial *m = NULL;
    float latent[16] = {0};
    float point[16];
    CHECK(gpb_model_latent_point(model, 0, point, dim + 1) == GPB_DIMENSION, "latent_point wrong dim");
    CHECK(gpb_model_latent_point(model, 100000, point, dim) == GPB_INVALID_ARGUMENT, "latent_point index");
    CHECK(gpb_model_latent_point(model, 0, NULL, dim) == GPB_NULL_POINTER, "latent_point(out NULL)");
    CHECK(gpb_material_new(model, latent, dim + 1, NULL, &m) == GPB_DIMENSION, "wrong dimension");
    CHECK(gpb_material_new(model, NULL, dim, NULL, &m) == GPB_NULL_POINTER, "latent NULL");
    CHECK(gpb_material_new(model, latent, dim, NULL, NULL) == GPB_NULL_POINTER, "out NULL");
    latent[0] = NAN;
    CHECK(gpb_material_new(model, latent, dim, NULL, &m) == GPB_NUMERIC, "NaN latent");
    latent[0] = INFINITY;
    CHECK(gpb_material_new(model, latent, dim, NULL, &m) == GPB_NUMERIC, "infinite latent");
    latent[0] = 0;
    GpbMaterialOptions o = gpb_material_options_default();
    CHECK(o.capacity == GPB_MAX_CAPACITY && o.interpolation == GPB_INTERP_NEAREST && o.clamp_negative, "defaults");
    o.capacity = 0;
    CHECK(gpb_material_new(model, latent, dim, &o, &m) == GPB_CAPACITY, "capacity 0");
    o.capacity = GPB_MAX_CAPACITY + 1;
    CHECK(gpb_material_new(model, latent, dim, &o, &m) == GPB_CAPACITY, "capacity too large");
    o = gpb_material_options_default();
    o.threshold = -1;
    CHECK(gpb_material_new(model, latent, dim, &o, &m) == GPB_INVALID_ARGUMENT, "negative threshold");
    o = gpb_material_options_default();
    o.interpolation = 7;
    CHECK(gpb_material_new(model, latent, dim, &o, &m) == GPB_INVALID_ARGUMENT, "unknown interpolation");
    CHECK(m == NULL, "no material was published");
}

static void training_points(GpbModel *model, uint32_t dim, const char *vectors_path) {
    size_t len = 0;
    unsigned char *buf = read_file(vectors_path, &len);
    CHECK(buf != NULL, "read %s", vectors_path);
    if (!buf) return;
    uint32_t count;
    size_t at = 0;
    memcpy(&count, buf + at, 4);
    at += 4;
    CHECK(count == gpb_model_material_count(model), "vector file covers every material");
    for (uint32_t i = 0; i < count; i++) {
        uint32_t k;
        memcpy(&k, buf + at, 4);
        at += 4;
        float latent[16];
        CHECK(gpb_model_latent_point(model, i, latent, dim) == GPB_OK, "latent_point %u", i);
        GpbMaterial *m = NULL;
        CHECK(gpb_material_new(model, latent, dim, NULL, &m) == GPB_OK, "material %u", i);
        if (!m) return;
        CHECK(gpb_material_row_count(m) == 1, "training point %u keeps exactly its row", i);
        CHECK(gpb_material_error_bound(m) == 0.0, "training point %u drops nothing", i);
        size_t mismatches = 0;
        float *wis = malloc(sizeof(float) * 3 * k), *wos = malloc(sizeof(float) * 3 * k);
        float *batch = malloc(sizeof(float) * 3 * k), *single = malloc(sizeof(float) * 3 * k);
        for (uint32_t r = 0; r < k; r++) {
            float rec[9];
            memcpy(rec, buf + at, sizeof rec);
            at += sizeof rec;
            memcpy(wis + 3 * r, rec, 12);
            memcpy(wos + 3 * r, rec + 3, 12);
            gpb_material_eval(m, rec, rec + 3, single + 3 * r);
            for (int c = 0; c < 3; c++) {
                if (!close_enough(single[3 * r + c], rec[6 + c])) {
                    if (mismatches++ < 5)
                        fprintf(stderr, "material %u record %u channel %d: %g vs %g\n", i, r, c,
                                single[3 * r + c], rec[6 + c]);
                }
            }
        }
        CHECK(mismatches == 0, "material %u: %zu of %u values differ", i, mismatches, 3 * k);
        CHECK(gpb_material_eval_batch(m, k, wis, wos, batch) == GPB_OK, "eval_batch");
        CHECK(memcmp(batch, single, sizeof(float) * 3 * k) == 0, "batch equals single evaluations");
        free(wis);
        free(wos);
        free(batch);
        free(single);
        gpb_material_free(m);
    }
    free(buf);
}

static void lifetimes_bytes_and_bake(const char *model_path, const char *bake_path) {
    size_t len = 0;
    unsigned char *bytes = read_file(model_path, &len);
    GpbModel *mapped = NULL, *borrowed = NULL;
    CHECK(gpb_model_open(model_path, &mapped) == GPB_OK, "open");
    CHECK(gpb_model_from_bytes(bytes, len, &borrowed) == GPB_OK, "from_bytes");
    if (!mapped || !borrowed) return;
    uint32_t n = gpb_model_material_count(mapped), dim = gpb_model_latent_dim(mapped);
    CHECK(n == gpb_model_material_count(borrowed) && dim == gpb_model_latent_dim(borrowed), "same model");
    for (uint32_t i = 0; i < n; i++) {
        const char *a = gpb_model_material_name(mapped, i), *b = gpb_model_material_name(borrowed, i);
        CHECK(a && b && strcmp(a, b) == 0 && strlen(a) > 0, "name %u", i);
    }
    CHECK(gpb_model_material_name(mapped, n) == NULL, "name out of range is NULL");
    float a[16], b[16], mid[16];
    gpb_model_latent_point(mapped, 0, a, dim);
    gpb_model_latent_point(mapped, n - 1, b, dim);
    for (uint32_t k = 0; k < dim; k++) mid[k] = 0.5f * (a[k] + b[k]);
    GpbMaterialOptions o = gpb_material_options_default();
    o.interpolation = GPB_INTERP_TRILINEAR;
    GpbMaterial *m1 = NULL, *m2 = NULL;
    CHECK(gpb_material_new(mapped, mid, dim, &o, &m1) == GPB_OK, "material between two points");
    CHECK(gpb_material_new(borrowed, mid, dim, &o, &m2) == GPB_OK, "same from bytes");
    /* The material keeps its model alive: free the models first. */
    gpb_model_free(mapped);
    gpb_model_free(borrowed);
    float wi[3] = {0.3f, 0.1f, 0.9f}, wo[3] = {-0.2f, 0.05f, 0.95f}, r1[3], r2[3];
    gpb_material_eval(m1, wi, wo, r1);
    gpb_material_eval(m2, wi, wo, r2);
    CHECK(memcmp(r1, r2, sizeof r1) == 0 && r1[0] >= 0 && isfinite(r1[0]), "mapped = borrowed after free");
    float nan_dir[3] = {NAN, 0, 1}, below[3] = {0, 0, -1};
    gpb_material_eval(m1, nan_dir, wo, r1);
    CHECK(r1[0] == 0 && r1[1] == 0 && r1[2] == 0, "NaN direction gives 0");
    gpb_material_eval(m1, below, wo, r1);
    CHECK(r1[0] == 0 && r1[1] == 0 && r1[2] == 0, "below the horizon gives 0");
    CHECK(gpb_material_bake(m1, bake_path) == GPB_OK, "bake");
    size_t baked_len = 0;
    unsigned char *baked = read_file(bake_path, &baked_len);
    CHECK(baked != NULL && baked_len > 12, "baked file exists");
    if (baked) {
        int32_t dims[3];
        memcpy(dims, baked, 12);
        CHECK(baked_len == 12 + 3 * 8 * (size_t)dims[0] * dims[1] * dims[2], "baked file has the MERL size");
        free(baked);
    }
    CHECK(gpb_material_bake(m1, "/nonexistent/dir/x.binary") == GPB_IO, "bake to a missing folder");
    gpb_material_free(m1);
    gpb_material_free(m2);
    free(bytes);
}


/* A fixed pseudo-random direction above the horizon, from an integer. */
static void direction(uint32_t k, float out[3]) {
    uint32_t h = k * 2654435761u;
    float u = (float)(h >> 8) / 16777216.0f, v = (float)((h * 2246822519u) >> 8) / 16777216.0f;
    float z = 0.02f + 0.98f * u, r = sqrtf(1.0f - z * z), phi = 6.2831853f * v;
    out[0] = r * cosf(phi);
    out[1] = r * sinf(phi);
    out[2] = z;
}

#define PAIRS 4000

typedef struct {
    const GpbMaterial *m;
    const float *want; /* PAIRS x 3, from the FULL bake */
    uint32_t start;
    int mismatches;
} LazyJob;

static void *lazy_worker(void *arg) {
    LazyJob *job = arg;
    const uint32_t pairs = quick ? PAIRS / 8 : PAIRS;
    for (uint32_t n = 0; n < pairs; n++) {
        uint32_t k = (n + job->start) % pairs; /* every thread in a different order */
        float wi[3], wo[3], rgb[3];
        direction(2 * k, wi);
        direction(2 * k + 1, wo);
        gpb_material_eval(job->m, wi, wo, rgb);
        if (memcmp(rgb, job->want + 3 * k, sizeof rgb) != 0) job->mismatches++;
    }
    return NULL;
}

/* GPB_BAKE_NONE, FULL and LAZY give the same BRDF (LAZY bit for bit FULL's, also from four
 * threads at once on one material), and every one samples: weight = eval cos / pdf, and the
 * pdf the sample reports is gpb_material_pdf's. */
static void bake_modes_and_sampling(GpbModel *model, uint32_t dim) {
    float a[16], b[16], mid[16];
    uint32_t n = gpb_model_material_count(model);
    gpb_model_latent_point(model, 0, a, dim);
    gpb_model_latent_point(model, n - 1, b, dim);
    for (uint32_t k = 0; k < dim; k++) mid[k] = 0.4f * a[k] + 0.6f * b[k];
    GpbMaterialOptions o = gpb_material_options_default();
    CHECK(o.bake == GPB_BAKE_NONE, "the default does not bake");
    o.bake = 3;
    GpbMaterial *bad = NULL;
    CHECK(gpb_material_new(model, mid, dim, &o, &bad) == GPB_INVALID_ARGUMENT && bad == NULL, "bake 3");
    const uint32_t last = quick ? GPB_INTERP_NEAREST : GPB_INTERP_TRILINEAR;
    for (uint32_t interp = GPB_INTERP_NEAREST; interp <= last; interp++) {
        GpbMaterial *m[3] = {NULL, NULL, NULL};
        for (uint32_t mode = 0; mode < 3; mode++) {
            o = gpb_material_options_default();
            o.interpolation = interp;
            o.bake = mode;
            CHECK(gpb_material_new(model, mid, dim, &o, &m[mode]) == GPB_OK, "bake mode %u", mode);
        }
        if (!m[0] || !m[1] || !m[2]) return;
        float *want = malloc(sizeof(float) * 3 * PAIRS);
        int far = 0;
        for (uint32_t k = 0; k < PAIRS; k++) {
            float wi[3], wo[3], none[3];
            direction(2 * k, wi);
            direction(2 * k + 1, wo);
            gpb_material_eval(m[1], wi, wo, want + 3 * k);
            gpb_material_eval(m[0], wi, wo, none);
            for (int c = 0; c < 3; c++)
                if (fabsf(none[c] - want[3 * k + c]) > 1e-5f * fabsf(none[c]) + 1e-7f) far++;
        }
        CHECK(far == 0, "interp %u: %d unbaked values differ from the bake", interp, far);
        pthread_t threads[4];
        LazyJob jobs[4];
        for (int t = 0; t < 4; t++) {
            jobs[t] = (LazyJob){m[2], want, (uint32_t)t * ((quick ? PAIRS / 8 : PAIRS) / 4), 0};
            CHECK(pthread_create(&threads[t], NULL, lazy_worker, &jobs[t]) == 0, "thread %d", t);
        }
        for (int t = 0; t < 4; t++) {
            pthread_join(threads[t], NULL);
            CHECK(jobs[t].mismatches == 0, "lazy thread %d: %d values differ from FULL", t, jobs[t].mismatches);
        }
        free(want);
        for (uint32_t mode = 0; mode < 3; mode++) {
            int bad_weight = 0, bad_pdf = 0, missing = 0;
            for (uint32_t k = 0; k < (quick ? 100u : 500u); k++) {
                float wo[3], u[2] = {(float)(k % 25) / 25.0f, (float)(k / 25) / 20.0f}, wi[3], pdf, w[3], f[3];
                direction(7 * k + 3, wo);
                CHECK(gpb_material_sample(m[mode], wo, u, wi, &pdf, w) == GPB_OK, "sample");
                if (!(pdf > 0)) {
                    missing++;
                    continue;
                }
                float len = sqrtf(wi[0] * wi[0] + wi[1] * wi[1] + wi[2] * wi[2]);
                gpb_material_eval(m[mode], wi, wo, f);
                float p2 = gpb_material_pdf(m[mode], wo, wi);
                if (fabsf(p2 - pdf) > 1e-6f * pdf || fabsf(len - 1.0f) > 1e-5f || wi[2] <= 0) bad_pdf++;
                for (int c = 0; c < 3; c++) {
                    float want_w = f[c] * wi[2] / len / pdf;
                    if (!(w[c] >= 0) || fabsf(w[c] - want_w) > 1e-5f * want_w + 1e-30f) bad_weight++;
                }
            }
            CHECK(missing == 0 && bad_pdf == 0 && bad_weight == 0,
                  "mode %u: %d missing, %d bad pdfs, %d bad weights", mode, missing, bad_pdf, bad_weight);
        }
        float below[3] = {0, 0, -1}, up[3] = {0, 0, 1}, u[2] = {0.5f, 0.5f}, wi[3], pdf = 1, w[3] = {1, 1, 1};
        CHECK(gpb_material_sample(m[2], below, u, wi, &pdf, w) == GPB_OK && pdf == 0 && w[0] == 0,
              "no sample below the horizon");
        CHECK(gpb_material_sample(m[2], up, NULL, wi, &pdf, w) == GPB_NULL_POINTER, "NULL u");
        CHECK(gpb_material_sample(NULL, up, u, wi, &pdf, w) == GPB_NULL_POINTER, "NULL material");
        CHECK(gpb_material_pdf(m[2], NULL, up) == 0 && gpb_material_pdf(NULL, up, up) == 0, "pdf of NULL");
        CHECK(gpb_material_pdf(m[2], up, below) == 0, "pdf below the horizon");
        for (uint32_t mode = 0; mode < 3; mode++) gpb_material_free(m[mode]);
    }
}

int main(int argc, char **argv) {
    if (argc != 6 && !(argc == 7 && strcmp(argv[6], "quick") == 0)) {
        fprintf(stderr, "usage: %s MODEL TRUNCATED WRONG_VERSION VECTORS BAKE_OUT [quick]\n", argv[0]);
        return 2;
    }
    quick = argc == 7;
    CHECK(strncmp(gpb_version(), "gpbrdf ", 7) == 0, "version %s", gpb_version());
    null_pointers(argv[1]);
    bad_files(argv[2], argv[3]);
    GpbModel *model = NULL;
    CHECK(gpb_model_open(argv[1], &model) == GPB_OK, "open %s", argv[1]);
    if (model) {
        uint32_t dim = gpb_model_latent_dim(model);
        CHECK(dim >= 1 && dim <= 16, "dim %u", dim);
        bad_materials(model, dim);
        training_points(model, dim, argv[4]);
        bake_modes_and_sampling(model, dim);
        gpb_model_free(model);
    }
    lifetimes_bytes_and_bake(argv[1], argv[5]);
    printf("%d passed, %d failed\n", passed, failed);
    return failed ? 1 : 0;
}
