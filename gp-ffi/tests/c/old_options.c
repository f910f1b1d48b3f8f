/* A caller compiled against an older, shorter GpbMaterialOptions (without its last members,
 * `clamp_negative`, `use_rows` and `reserved`): tests/options_abi.rs writes that header and builds this
 * program against it.
 *   old_options MODEL
 * Its options must work with the newer library, which takes the default for the missing field
 * and never reads past struct_size. Prints "struct_size N", then "N passed, M failed". */
#include "gpbrdf.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"

/* The material's values at a few pairs equal `reference`'s, bit for bit. */
static int same_values(const GpbMaterial *m, const GpbMaterial *reference) {
    for (int k = 0; k < 200; k++) {
        float t = 0.0314f * (float)k;
        float wi[3] = {0.6f * cosf(t), 0.6f * sinf(t), 0.8f}, wo[3] = {-0.3f, 0.4f * sinf(2 * t), 0.86f};
        float a[3], b[3];
        gpb_material_eval(m, wo, wi, a);
        gpb_material_eval(reference, wo, wi, b);
        if (memcmp(a, b, sizeof a) != 0) return 0;
    }
    return 1;
}

int main(int argc, char **argv) {
    if (argc != 2) {
        fprintf(stderr, "usage: %s MODEL\n", argv[0]);
        return 2;
    }
    GpbModel *model = NULL;
    CHECK(gpb_model_open(argv[1], &model) == GPB_OK, "open %s", argv[1]);
    if (!model) return 1;
    size_t dim = gpb_model_latent_dim(model);
    double a[16], b[16], mid[16];
    CHECK(dim <= 16 && gpb_model_latent_point(model, 0, a, dim) == GPB_OK, "latent point 0");
    CHECK(gpb_model_latent_point(model, 1, b, dim) == GPB_OK, "latent point 1");
    for (size_t k = 0; k < dim; k++) mid[k] = 0.5 * (a[k] + b[k]);

    GpbMaterialOptions o = gpb_material_options_default();
    printf("struct_size %zu\n", o.struct_size);
    CHECK(o.struct_size == sizeof o, "the inline default uses this program's sizeof");
    GpbMaterial *reference = NULL, *m = NULL;
    CHECK(gpb_material_new(model, mid, dim, NULL, &reference) == GPB_OK, "defaults (NULL options)");

    /* Exactly sizeof bytes on the heap: memcheck reports any read past them. */
    GpbMaterialOptions *exact = malloc(sizeof *exact);
    *exact = o;
    CHECK(gpb_material_new(model, mid, dim, exact, &m) == GPB_OK, "the shorter struct");
    CHECK(m && same_values(m, reference), "the shorter struct gives the defaults' material");
    gpb_material_free(m);
    m = NULL;
    exact->capacity = 1;
    CHECK(gpb_material_new(model, mid, dim, exact, &m) == GPB_OK, "capacity 1");
    CHECK(gpb_material_row_count(m) == 1, "the fields it has are read: %zu rows", gpb_material_row_count(m));
    float wo[3] = {0.1f, 0.2f, 0.97f}, u[2] = {0.3f, 0.6f}, wi[3], pdf = 0, w[3];
    CHECK(gpb_material_sample(m, wo, u, wi, &pdf, w) == GPB_OK && pdf > 0, "samples");
    gpb_material_free(m);
    m = NULL;
    free(exact);

    /* Where a newer struct has `clamp_negative`, `use_rows` and `reserved`, bytes of 0xff: were they read,
     * the reserved bytes would be refused. */
    unsigned char *wide = malloc(sizeof o + 16);
    memcpy(wide, &o, sizeof o);
    memset(wide + sizeof o, 0xff, 16);
    CHECK(gpb_material_new(model, mid, dim, (const GpbMaterialOptions *)(void *)wide, &m) == GPB_OK,
          "bytes past struct_size are not read");
    CHECK(m && same_values(m, reference), "and the default clamping applies");
    gpb_material_free(m);
    free(wide);

    gpb_material_free(reference);
    gpb_model_free(model);
    printf("%d passed, %d failed\n", passed, failed);
    return failed ? 1 : 0;
}
