// Soak test of libgpbrdf: for a bounded time, evaluator threads evaluate, batch-evaluate,
// sample and take pdfs of three shared materials (no bake, full bake, lazy bake) and compare
// every result bit for bit with a single-threaded evaluation of the same inputs made first;
// churn threads meanwhile open and free models and create and free materials (of every bake
// kind), some on a model of their own freed before its material, some on the evaluators' model.
//
// usage: soak MODEL.gpb SECONDS EVALUATORS CHURNERS [SHARED_LAZY]
// SHARED_LAZY 0 leaves the shared lazy material out of the evaluators' loop (for helgrind, which
// does not model the atomics its concurrent fill synchronises with). Prints one summary line;
// exits 1 on the first mismatch or failed call.
#include <pthread.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "gpbrdf.h"

#define PAIRS 256

static const char *model_path;
static double seconds;
static unsigned materials = 3;  // shared materials the evaluators use
static GpbMaterial *shared[3];
static const GpbModel *shared_model;
static float wi[PAIRS][3], wo[PAIRS][3], us[PAIRS][2];
static float want_eval[3][PAIRS][3], want_wi[3][PAIRS][3], want_pdf[3][PAIRS], want_weight[3][PAIRS][3];
static float want_pdf_of[3][PAIRS];

static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

static void fail(const char *what, unsigned k) {
    fprintf(stderr, "soak: %s (pair %u): %s\n", what, k, gpb_last_error_message());
    exit(1);
}

// Uniform directions on the upper hemisphere, from a 64-bit LCG.
static float unit_random(uint64_t *s) {
    *s = *s * 6364136223846793005ull + 1442695040888963407ull;
    return (float)((*s >> 40) * (1.0 / 16777216.0));
}

static void hemisphere(uint64_t *s, float out[3]) {
    float z = unit_random(s), phi = 6.2831853f * unit_random(s);
    float r = 1.0f - z * z > 0 ? __builtin_sqrtf(1.0f - z * z) : 0.0f;
    out[0] = r * __builtin_cosf(phi);
    out[1] = r * __builtin_sinf(phi);
    out[2] = z;
}

// Everything a thread computes for material m at pair k, into the given slots.
static void compute(const GpbMaterial *m, unsigned k, float eval[3], float dir[3], float *pdf, float weight[3],
                    float *pdf_of) {
    gpb_material_eval(m, wo[k], wi[k], eval);
    if (gpb_material_sample(m, wo[k], us[k], dir, pdf, weight) != GPB_OK) fail("sample", k);
    *pdf_of = gpb_material_pdf(m, wo[k], wi[k]);
}

static int same(const float *a, const float *b, size_t n) { return memcmp(a, b, n * sizeof(float)) == 0; }

static void *evaluator(void *arg) {
    unsigned id = (unsigned)(uintptr_t)arg, rounds = 0;
    float batch[PAIRS][3];
    double end = now() + seconds;
    while (now() < end) {
        for (unsigned m = 0; m < materials; m++) {
            for (unsigned j = 0; j < PAIRS; j++) {
                unsigned k = (j * 7 + id * 13 + rounds) % PAIRS;  // each thread its own order
                float e[3], d[3], p, w[3], q;
                compute(shared[m], k, e, d, &p, w, &q);
                if (!same(e, want_eval[m][k], 3) || !same(d, want_wi[m][k], 3) || p != want_pdf[m][k] ||
                    !same(w, want_weight[m][k], 3) || q != want_pdf_of[m][k])
                    fail("a result differs from the single-threaded one", k);
            }
            if (gpb_material_eval_batch(shared[m], PAIRS, &wo[0][0], &wi[0][0], &batch[0][0]) != GPB_OK)
                fail("eval_batch", 0);
            if (!same(&batch[0][0], &want_eval[m][0][0], 3 * PAIRS)) fail("eval_batch differs", 0);
        }
        rounds++;
    }
    return (void *)(uintptr_t)rounds;
}

static void *churner(void *arg) {
    unsigned id = (unsigned)(uintptr_t)arg, rounds = 0;
    double end = now() + seconds;
    while (now() < end) {
        GpbModel *model = NULL;
        if (gpb_model_open(model_path, &model) != GPB_OK) fail("open", 0);
        size_t dim = gpb_model_latent_dim(model);
        double latent[16] = {0};
        if (gpb_model_latent_point(model, rounds % gpb_model_material_count(model), latent, dim) != GPB_OK)
            fail("latent_point", 0);
        latent[0] += 0.1 * (double)(id + 1);
        GpbMaterialOptions o = gpb_material_options_default();
        o.bake = rounds % 3;
        GpbMaterial *m = NULL, *n = NULL;
        // One material on the fresh model (freed before it, so the material keeps it alive), one
        // on the evaluators' model.
        if (gpb_material_new(model, latent, dim, &o, &m) != GPB_OK) fail("material_new", 0);
        gpb_model_free(model);
        if (gpb_material_new(shared_model, latent, dim, &o, &n) != GPB_OK) fail("material_new (shared)", 0);
        float e[3], d[3], p, w[3];
        gpb_material_eval(m, wo[rounds % PAIRS], wi[rounds % PAIRS], e);
        // A first sample builds the material's sampling table (262,144 lookups): now and then.
        if (rounds % 8 == 0 && gpb_material_sample(n, wo[rounds % PAIRS], us[rounds % PAIRS], d, &p, w) != GPB_OK)
            fail("sample", 0);
        gpb_material_free(m);
        gpb_material_free(n);
        rounds++;
    }
    return (void *)(uintptr_t)rounds;
}

int main(int argc, char **argv) {
    if (argc != 5 && argc != 6) {
        fprintf(stderr, "usage: %s MODEL.gpb SECONDS EVALUATORS CHURNERS [SHARED_LAZY]\n", argv[0]);
        return 2;
    }
    if (argc == 6 && atoi(argv[5]) == 0) materials = 2;
    model_path = argv[1];
    seconds = atof(argv[2]);
    unsigned evaluators = (unsigned)atoi(argv[3]), churners = (unsigned)atoi(argv[4]);
    if (evaluators > 64 || churners > 64) return 2;

    GpbModel *model = NULL;
    if (gpb_model_open(model_path, &model) != GPB_OK) fail("open", 0);
    size_t dim = gpb_model_latent_dim(model);
    double a[16] = {0}, b[16] = {0}, latent[16] = {0};
    gpb_model_latent_point(model, 0, a, dim);
    gpb_model_latent_point(model, 1, b, dim);
    for (size_t k = 0; k < dim; k++) latent[k] = 0.5 * (a[k] + b[k]);
    for (unsigned m = 0; m < 3; m++) {
        GpbMaterialOptions o = gpb_material_options_default();
        o.bake = m;  // GPB_BAKE_NONE, GPB_BAKE_FULL, GPB_BAKE_LAZY
        if (gpb_material_new(model, latent, dim, &o, &shared[m]) != GPB_OK) fail("material_new", m);
    }
    // The churners make materials on this model; the evaluators' materials hold it too.
    shared_model = model;
    uint64_t s = 12345;
    for (unsigned k = 0; k < PAIRS; k++) {
        hemisphere(&s, wi[k]);
        hemisphere(&s, wo[k]);
        us[k][0] = unit_random(&s);
        us[k][1] = unit_random(&s);
    }
    // The single-threaded reference. The lazy material's first sample builds its sampling table
    // here; its lazy blocks are filled by whichever thread comes first, and must give these bits.
    for (unsigned m = 0; m < 3; m++)
        for (unsigned k = 0; k < PAIRS; k++)
            compute(shared[m], k, want_eval[m][k], want_wi[m][k], &want_pdf[m][k], want_weight[m][k],
                    &want_pdf_of[m][k]);
    // A fresh lazy material, touched first by the threads themselves.
    {
        GpbMaterialOptions o = gpb_material_options_default();
        o.bake = GPB_BAKE_LAZY;
        GpbMaterial *fresh = NULL;
        if (gpb_material_new(model, latent, dim, &o, &fresh) != GPB_OK) fail("material_new (lazy)", 0);
        gpb_material_free(shared[2]);
        shared[2] = fresh;
    }

    pthread_t threads[128];
    unsigned count = 0;
    for (unsigned t = 0; t < evaluators; t++)
        pthread_create(&threads[count++], NULL, evaluator, (void *)(uintptr_t)t);
    for (unsigned t = 0; t < churners; t++) pthread_create(&threads[count++], NULL, churner, (void *)(uintptr_t)t);
    unsigned long evaluated = 0, churned = 0;
    for (unsigned t = 0; t < count; t++) {
        void *r;
        pthread_join(threads[t], &r);
        if (t < evaluators)
            evaluated += (uintptr_t)r;
        else
            churned += (uintptr_t)r;
    }
    for (unsigned m = 0; m < 3; m++) gpb_material_free(shared[m]);
    gpb_model_free(model);
    printf("soak: %u evaluator and %u churn threads on %u shared materials for %.2f s: %lu evaluation rounds (%lu "
           "results compared), %lu create/free rounds\n",
           evaluators, churners, materials, seconds, evaluated, evaluated * materials * PAIRS * 6, churned);
    return 0;
}
