/* Exercises every entry point of libgpbrdf, good input and bad. Driven by tests/c_api.rs, which
 * makes the files named on the command line:
 *   api_test MODEL TRUNCATED WRONG_VERSION VECTORS BAKE_OUT [quick]
 * VECTORS: u32 material count, then per material u32 K and K records of 9 floats
 * (wo, wi, expected rgb): bins of that training material, evaluated at the bin centres.
 * Prints "N passed, M failed" and exits non-zero on any failure. */
#include "gpbrdf.h"

#include <float.h>
#include <stdint.h>
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"

/* "quick" (under valgrind): fewer pairs, and sampling with nearest lookups only. */
static int quick;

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
    double v[16] = {0};
    float wi[3] = {0, 0, 1}, wo[3] = {0, 0, 1}, rgb[3] = {1, 1, 1};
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
    gpb_material_eval(NULL, wo, wi, rgb);
    CHECK(rgb[0] == 0 && rgb[1] == 0 && rgb[2] == 0, "eval(NULL material) gives 0");
    gpb_material_eval(NULL, NULL, NULL, NULL); /* must not crash */
    CHECK(gpb_material_eval_batch(NULL, 1, wo, wi, rgb) == GPB_NULL_POINTER, "eval_batch(NULL)");
    CHECK(gpb_material_write_merl(NULL, "x.binary") == GPB_NULL_POINTER, "write_merl(NULL)");
    CHECK(gpb_material_bake(NULL, rgb, 3) == GPB_NULL_POINTER, "bake(NULL)");
    CHECK(gpb_material_row_count(NULL) == 0, "row_count(NULL)");
    CHECK(gpb_material_error_bound_max(NULL) == 0.0, "error_bound_max(NULL)");
    CHECK(gpb_material_error_bound_rms(NULL) == 0.0, "error_bound_rms(NULL)");
    float u[2] = {0.5f, 0.5f}, pdf = 1;
    CHECK(gpb_material_sample_batch(NULL, 1, wo, u, wi, &pdf, rgb) == GPB_NULL_POINTER, "sample_batch(NULL)");
    CHECK(gpb_material_pdf_batch(NULL, 1, wo, wi, &pdf) == GPB_NULL_POINTER, "pdf_batch(NULL)");
    CHECK(gpb_material_options_init(NULL, sizeof(GpbMaterialOptions)) == GPB_NULL_POINTER, "options_init(NULL)");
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

static void bad_materials(GpbModel *model, size_t dim) {
    GpbMaterial *m = NULL;
    double latent[16] = {0};
    double point[16];
    CHECK(gpb_model_latent_point(model, 0, point, dim + 1) == GPB_DIMENSION, "latent_point wrong dim");
    CHECK(gpb_model_latent_point(model, 100000, point, dim) == GPB_INVALID_ARGUMENT, "latent_point index");
    CHECK(gpb_model_latent_point(model, SIZE_MAX, point, dim) == GPB_INVALID_ARGUMENT, "latent_point SIZE_MAX");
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
    CHECK(o.struct_size == sizeof(GpbMaterialOptions), "struct_size %zu", o.struct_size);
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

/* struct_size: this header's size works; zero and too small fail, naming struct_size; a larger
 * struct (a newer caller) works when its unknown tail is zero and fails otherwise.
 * tests/c/old_options.c checks a caller compiled against a shorter struct. */
static void options_struct_size(GpbModel *model, size_t dim) {
    double latent[16] = {0};
    GpbMaterial *m = NULL;
    GpbMaterialOptions o = gpb_material_options_default();
    o.struct_size = 0;
    CHECK(gpb_material_new(model, latent, dim, &o, &m) == GPB_INVALID_ARGUMENT && m == NULL, "struct_size 0");
    CHECK(strstr(gpb_last_error_message(), "struct_size") != NULL, "names struct_size: %s", gpb_last_error_message());
    o.struct_size = sizeof(size_t);
    CHECK(gpb_material_new(model, latent, dim, &o, &m) == GPB_INVALID_ARGUMENT && m == NULL, "struct_size 8");
    o.struct_size = 1u << 20;
    CHECK(gpb_material_new(model, latent, dim, &o, &m) == GPB_INVALID_ARGUMENT && m == NULL, "struct_size 1 MiB");
    CHECK(gpb_material_options_init(&o, 4) == GPB_INVALID_ARGUMENT, "options_init with 4 bytes");
    /* Through capacity only: the rest are defaults. */
    o = gpb_material_options_default();
    o.capacity = 2;
    o.struct_size = offsetof(GpbMaterialOptions, capacity) + sizeof o.capacity;
    o.bake = 99; /* past struct_size: never read */
    CHECK(gpb_material_new(model, latent, dim, &o, &m) == GPB_OK, "struct_size through capacity");
    CHECK(gpb_material_row_count(m) <= 2, "capacity read: %zu rows", gpb_material_row_count(m));
    gpb_material_free(m);
    m = NULL;
    /* Reserved bytes are a later field's: non-zero ones are refused. */
    o = gpb_material_options_default();
    o.reserved[5] = 1;
    CHECK(gpb_material_new(model, latent, dim, &o, &m) == GPB_INVALID_ARGUMENT && m == NULL, "reserved byte set");
    CHECK(strstr(gpb_last_error_message(), "reserved") != NULL, "names reserved: %s", gpb_last_error_message());
    CHECK(sizeof o == offsetof(GpbMaterialOptions, reserved) + sizeof o.reserved, "no padding at the end");
    struct {
        GpbMaterialOptions known;
        uint64_t future[3];
    } newer;
    CHECK(gpb_material_options_init(&newer.known, sizeof newer) == GPB_OK, "options_init of a larger struct");
    CHECK(newer.known.struct_size == sizeof newer && newer.future[0] == 0 && newer.future[2] == 0,
          "init zeroes the unknown tail");
    newer.known.capacity = 3;
    CHECK(gpb_material_new(model, latent, dim, &newer.known, &m) == GPB_OK, "larger struct, zero tail");
    CHECK(gpb_material_row_count(m) <= 3, "larger struct's capacity read");
    gpb_material_free(m);
    m = NULL;
    newer.future[1] = 7;
    CHECK(gpb_material_new(model, latent, dim, &newer.known, &m) == GPB_INVALID_ARGUMENT && m == NULL,
          "larger struct, non-zero tail");
    CHECK(strstr(gpb_last_error_message(), "struct_size") != NULL, "names struct_size: %s", gpb_last_error_message());
}

static void training_points(GpbModel *model, size_t dim, const char *vectors_path) {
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
        double latent[16];
        CHECK(gpb_model_latent_point(model, i, latent, dim) == GPB_OK, "latent_point %u", i);
        GpbMaterial *m = NULL;
        CHECK(gpb_material_new(model, latent, dim, NULL, &m) == GPB_OK, "material %u", i);
        if (!m) return;
        CHECK(gpb_material_row_count(m) == 1, "training point %u keeps exactly its row", i);
        CHECK(gpb_material_error_bound_max(m) == 0.0, "training point %u drops nothing", i);
        CHECK(gpb_material_error_bound_rms(m) == 0.0, "training point %u drops nothing (rms)", i);
        size_t mismatches = 0;
        float *wis = malloc(sizeof(float) * 3 * k), *wos = malloc(sizeof(float) * 3 * k);
        float *batch = malloc(sizeof(float) * 3 * k), *single = malloc(sizeof(float) * 3 * k);
        for (uint32_t r = 0; r < k; r++) {
            float rec[9];
            memcpy(rec, buf + at, sizeof rec);
            at += sizeof rec;
            memcpy(wos + 3 * r, rec, 12);
            memcpy(wis + 3 * r, rec + 3, 12);
            gpb_material_eval(m, wos + 3 * r, wis + 3 * r, single + 3 * r);
            for (int c = 0; c < 3; c++) {
                if (!close_enough(single[3 * r + c], rec[6 + c])) {
                    if (mismatches++ < 5)
                        fprintf(stderr, "material %u record %u channel %d: %g vs %g\n", i, r, c,
                                single[3 * r + c], rec[6 + c]);
                }
            }
        }
        CHECK(mismatches == 0, "material %u: %zu of %u values differ", i, mismatches, 3 * k);
        CHECK(gpb_material_eval_batch(m, k, wos, wis, batch) == GPB_OK, "eval_batch");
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
    size_t n = gpb_model_material_count(mapped), dim = gpb_model_latent_dim(mapped);
    CHECK(n == gpb_model_material_count(borrowed) && dim == gpb_model_latent_dim(borrowed), "same model");
    for (size_t i = 0; i < n; i++) {
        const char *a = gpb_model_material_name(mapped, i), *b = gpb_model_material_name(borrowed, i);
        CHECK(a && b && strcmp(a, b) == 0 && strlen(a) > 0, "name %zu", i);
    }
    CHECK(gpb_model_material_name(mapped, n) == NULL, "name out of range is NULL");
    double a[16], b[16], mid[16];
    gpb_model_latent_point(mapped, 0, a, dim);
    gpb_model_latent_point(mapped, n - 1, b, dim);
    for (size_t k = 0; k < dim; k++) mid[k] = 0.5 * (a[k] + b[k]);
    GpbMaterialOptions o = gpb_material_options_default();
    o.interpolation = GPB_INTERP_TRILINEAR;
    GpbMaterial *m1 = NULL, *m2 = NULL;
    CHECK(gpb_material_new(mapped, mid, dim, &o, &m1) == GPB_OK, "material between two points");
    CHECK(gpb_material_new(borrowed, mid, dim, &o, &m2) == GPB_OK, "same from bytes");
    /* The material keeps its model alive: free the models first. */
    gpb_model_free(mapped);
    gpb_model_free(borrowed);
    float wi[3] = {0.3f, 0.1f, 0.9f}, wo[3] = {-0.2f, 0.05f, 0.95f}, r1[3], r2[3];
    gpb_material_eval(m1, wo, wi, r1);
    gpb_material_eval(m2, wo, wi, r2);
    CHECK(memcmp(r1, r2, sizeof r1) == 0 && r1[0] >= 0 && isfinite(r1[0]), "mapped = borrowed after free");
    float nan_dir[3] = {NAN, 0, 1}, below[3] = {0, 0, -1};
    gpb_material_eval(m1, wo, nan_dir, r1);
    CHECK(r1[0] == 0 && r1[1] == 0 && r1[2] == 0, "NaN direction gives 0");
    gpb_material_eval(m1, wo, below, r1);
    CHECK(r1[0] == 0 && r1[1] == 0 && r1[2] == 0, "below the horizon gives 0");
    CHECK(gpb_material_error_bound_rms(m1) <= gpb_material_error_bound_max(m1), "rms bound <= max bound");
    CHECK(gpb_material_write_merl(m1, bake_path) == GPB_OK, "write_merl");
    size_t baked_len = 0;
    unsigned char *baked = read_file(bake_path, &baked_len);
    CHECK(baked != NULL && baked_len > 12, "baked file exists");
    if (baked) {
        int32_t dims[3];
        memcpy(dims, baked, 12);
        CHECK(baked_len == 12 + 3 * 8 * (size_t)dims[0] * dims[1] * dims[2], "baked file has the MERL size");
        free(baked);
    }
    CHECK(gpb_material_write_merl(m1, "/nonexistent/dir/x.binary") == GPB_IO, "write_merl to a missing folder");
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
        gpb_material_eval(job->m, wo, wi, rgb);
        if (memcmp(rgb, job->want + 3 * k, sizeof rgb) != 0) job->mismatches++;
    }
    return NULL;
}

/* Bit-identical batches: sample_batch and pdf_batch against one call per row, over random rows
 * with edge cases among them (below the horizon, NaN, zero, u outside [0, 1) or NaN). */
static void batches_equal_single_calls(const GpbMaterial *m, uint32_t mode) {
    const size_t n = quick ? 300 : 3000;
    float *wo = malloc(sizeof(float) * 3 * n), *wi_in = malloc(sizeof(float) * 3 * n);
    float *u = malloc(sizeof(float) * 2 * n);
    float *wi = malloc(sizeof(float) * 3 * n), *pdf = malloc(sizeof(float) * n), *w = malloc(sizeof(float) * 3 * n);
    float *wi1 = malloc(sizeof(float) * 3 * n), *pdf1 = malloc(sizeof(float) * n), *w1 = malloc(sizeof(float) * 3 * n);
    float *p_batch = malloc(sizeof(float) * n), *p_single = malloc(sizeof(float) * n);
    uint32_t h = 12345u + mode;
    for (size_t k = 0; k < n; k++) {
        direction((uint32_t)(3 * k + mode), wo + 3 * k);
        direction((uint32_t)(3 * k + 1 + mode), wi_in + 3 * k);
        h = h * 1664525u + 1013904223u;
        u[2 * k] = (float)(h >> 8) / 16777216.0f;
        h = h * 1664525u + 1013904223u;
        u[2 * k + 1] = (float)(h >> 8) / 16777216.0f;
        float *edge = (k % 2) ? wo + 3 * k : wi_in + 3 * k;
        switch (k % 11) {
        case 0: edge[2] = -edge[2]; break;           /* below the horizon */
        case 1: edge[0] = NAN; break;                 /* NaN */
        case 2: edge[0] = edge[1] = edge[2] = 0; break; /* zero */
        case 3: edge[2] = 0; break;                   /* on the horizon */
        case 4: u[2 * k] = NAN; break;
        case 5: u[2 * k + 1] = 1.5f; u[2 * k] = -0.25f; break;
        case 6: edge[0] *= 1e20f; edge[1] *= 1e20f; edge[2] *= 1e20f; break; /* far from unit */
        case 7: edge[2] = INFINITY; break;
        default: break;
        }
    }
    CHECK(gpb_material_sample_batch(m, n, wo, u, wi, pdf, w) == GPB_OK, "sample_batch");
    CHECK(gpb_material_pdf_batch(m, n, wo, wi_in, p_batch) == GPB_OK, "pdf_batch");
    int sampled = 0;
    for (size_t k = 0; k < n; k++) {
        CHECK(gpb_material_sample(m, wo + 3 * k, u + 2 * k, wi1 + 3 * k, pdf1 + k, w1 + 3 * k) == GPB_OK, "sample");
        p_single[k] = gpb_material_pdf(m, wo + 3 * k, wi_in + 3 * k);
        if (pdf1[k] > 0) sampled++;
    }
    CHECK(memcmp(wi, wi1, sizeof(float) * 3 * n) == 0 && memcmp(pdf, pdf1, sizeof(float) * n) == 0 &&
              memcmp(w, w1, sizeof(float) * 3 * n) == 0,
          "mode %u: sample_batch differs from gpb_material_sample", mode);
    CHECK(memcmp(p_batch, p_single, sizeof(float) * n) == 0, "mode %u: pdf_batch differs from gpb_material_pdf", mode);
    CHECK(sampled > (int)n / 2, "mode %u: only %d of %zu rows sampled", mode, sampled, n);
    /* n = 0 touches nothing; NULL arrays are refused whatever n is. */
    CHECK(gpb_material_sample_batch(m, 0, wo, u, wi, pdf, w) == GPB_OK, "sample_batch n = 0");
    CHECK(gpb_material_pdf_batch(m, 0, wo, wi_in, p_batch) == GPB_OK, "pdf_batch n = 0");
    CHECK(gpb_material_sample_batch(m, 0, wo, NULL, wi, pdf, w) == GPB_NULL_POINTER, "sample_batch NULL u");
    CHECK(gpb_material_sample_batch(m, 1, wo, u, wi, pdf, NULL) == GPB_NULL_POINTER, "sample_batch NULL weight");
    CHECK(gpb_material_pdf_batch(m, 1, wo, wi_in, NULL) == GPB_NULL_POINTER, "pdf_batch NULL pdf");
    CHECK(gpb_material_sample_batch(m, SIZE_MAX / 4, wo, u, wi, pdf, w) == GPB_INVALID_ARGUMENT, "sample_batch huge n");
    CHECK(gpb_material_pdf_batch(m, SIZE_MAX / 4, wo, wi_in, p_batch) == GPB_INVALID_ARGUMENT, "pdf_batch huge n");
    free(wo); free(wi_in); free(u); free(wi); free(pdf); free(w); free(wi1); free(pdf1); free(w1);
    free(p_batch); free(p_single);
}

/* GPB_BAKE_NONE, FULL and LAZY give the same BRDF (LAZY bit for bit FULL's, also from four
 * threads at once on one material), and every one samples: weight = eval cos / pdf, and the
 * pdf the sample reports is gpb_material_pdf's. */
static void bake_modes_and_sampling(GpbModel *model, size_t dim) {
    double a[16], b[16], mid[16];
    size_t n = gpb_model_material_count(model);
    gpb_model_latent_point(model, 0, a, dim);
    gpb_model_latent_point(model, n - 1, b, dim);
    for (size_t k = 0; k < dim; k++) mid[k] = 0.4 * a[k] + 0.6 * b[k];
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
            gpb_material_eval(m[1], wo, wi, want + 3 * k);
            gpb_material_eval(m[0], wo, wi, none);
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
                gpb_material_eval(m[mode], wo, wi, f);
                float p2 = gpb_material_pdf(m[mode], wo, wi);
                if (fabsf(p2 - pdf) > 1e-6f * pdf || fabsf(len - 1.0f) > 1e-5f || wi[2] <= 0) bad_pdf++;
                for (int c = 0; c < 3; c++) {
                    float want_w = f[c] * wi[2] / len / pdf;
                    if (!(w[c] >= 0) || fabsf(w[c] - want_w) > 1e-5f * want_w + 1e-30f) bad_weight++;
                }
            }
            CHECK(missing == 0 && bad_pdf == 0 && bad_weight == 0,
                  "mode %u: %d missing, %d bad pdfs, %d bad weights", mode, missing, bad_pdf, bad_weight);
            batches_equal_single_calls(m[mode], mode);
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
        size_t dim = gpb_model_latent_dim(model);
        CHECK(dim >= 1 && dim <= 16, "dim %zu", dim);
        options_struct_size(model, dim);
        bad_materials(model, dim);
        training_points(model, dim, argv[4]);
        bake_modes_and_sampling(model, dim);
        gpb_model_free(model);
    }
    lifetimes_bytes_and_bake(argv[1], argv[5]);
    printf("%d passed, %d failed\n", passed, failed);
    return failed ? 1 : 0;
}
