/* The C test programs' one check: counts passes and failures, and prints each failure with its
 * place, condition, message and libgpbrdf's last error. Include after gpbrdf.h and stdio.h;
 * a program prints "N passed, M failed" from `passed` and `failed` at its end. */
#ifndef GPB_TEST_CHECK_H
#define GPB_TEST_CHECK_H

static int passed, failed;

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

#endif
