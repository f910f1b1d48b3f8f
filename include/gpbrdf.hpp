// C++ owners for libgpbrdf's C objects (hand-written; gpbrdf.h is generated). Header-only:
// `gpb::Model` and `gpb::Material` free their object when they go out of scope, and
// `gpb::check` turns a failed status into an exception carrying gpb_last_error_message().
#ifndef GPBRDF_HPP
#define GPBRDF_HPP

#include "gpbrdf.h"

#include <memory>
#include <stdexcept>
#include <string>

namespace gpb {

struct ModelDeleter {
    void operator()(GpbModel *m) const { gpb_model_free(m); }
};
struct MaterialDeleter {
    void operator()(GpbMaterial *m) const { gpb_material_free(m); }
};
using Model = std::unique_ptr<GpbModel, ModelDeleter>;
using Material = std::unique_ptr<GpbMaterial, MaterialDeleter>;

// Throws std::runtime_error("what: <the library's message>") unless `status` is GPB_OK.
inline void check(GpbStatus status, const char *what) {
    if (status != GPB_OK) throw std::runtime_error(std::string(what) + ": " + gpb_last_error_message());
}

// Opens and validates a model file.
inline Model open_model(const char *path) {
    GpbModel *raw = nullptr;
    check(gpb_model_open(path, &raw), "gpb_model_open");
    return Model(raw);
}

}  // namespace gpb

#endif  // GPBRDF_HPP
