// A small C++17 renderer on libgpbrdf: a row of spheres, one per material (latent points of
// training materials and points between them), lit by directional lights and a sky with a
// bright window, multithreaded, tone-mapped and written as a binary PPM. The sky is
// path-traced (one bounce) with SPP samples per pixel, drawn by gpb_material_sample
// ("importance", the default) or cosine-weighted ("cosine"), so the two can be compared at
// equal samples. Materials are baked lazily (GPB_BAKE_LAZY): only the bins the image reads.
//
//   render MODEL.gpb OUT.ppm [WIDTH] [THREADS] [SPP] [importance|cosine]
//
// Build (from the repository root, after `cargo build --release -p gp-ffi`):
//   c++ -std=c++17 -O2 -pthread -Iinclude examples/cpp-render/render.cpp
//       target/release/libgpbrdf.a -ldl -lm -o render
#include "gpbrdf.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace {

using Vec3 = std::array<float, 3>;

using gpb::check;
using gpb::Material;
using gpb::Model;
using gpb::open_model;

Material make_material(const GpbModel *model, const std::vector<double> &latent) {
    GpbMaterial *raw = nullptr;
    GpbMaterialOptions options = gpb_material_options_default();
    options.interpolation = GPB_INTERP_TRILINEAR;
    options.bake = GPB_BAKE_LAZY;
    check(gpb_material_new(model, latent.data(), latent.size(), &options, &raw),
          "gpb_material_new");
    return Material(raw);
}

float dot(const Vec3 &a, const Vec3 &b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

Vec3 normalize(Vec3 v) {
    float l = std::sqrt(dot(v, v));
    return {v[0] / l, v[1] / l, v[2] / l};
}

Vec3 cross(const Vec3 &a, const Vec3 &b) {
    return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}

// Expresses world vector v in the shading frame (t, b, n).
Vec3 to_local(const Vec3 &v, const Vec3 &t, const Vec3 &b, const Vec3 &n) {
    return {dot(v, t), dot(v, b), dot(v, n)};
}

struct Light {
    Vec3 direction;  // towards the light
    float intensity; // irradiance at normal incidence
};

// Sky radiance towards world direction w (+y up): a gradient and a bright window.
float sky(const Vec3 &w) {
    if (w[1] < 0.0f) return 0.05f;
    const bool window = w[1] > 0.4f && w[1] < 0.8f && w[0] > 0.2f && w[0] < 0.7f;
    return window ? 5.0f : 0.3f + 0.3f * w[1];
}

// A small per-pixel generator (xorshift), deterministic for a given pixel.
struct Rng {
    uint32_t state;
    float next() {
        state ^= state << 13;
        state ^= state >> 17;
        state ^= state << 5;
        return static_cast<float>(state >> 8) / 16777216.0f;
    }
};

}  // namespace

int main(int argc, char **argv) {
    if (argc < 3) {
        std::fprintf(stderr, "usage: %s MODEL.gpb OUT.ppm [WIDTH] [THREADS] [SPP] [importance|cosine]\n", argv[0]);
        return 2;
    }
    try {
        const int width = argc > 3 ? std::atoi(argv[3]) : 640;
        const unsigned threads = argc > 4 ? static_cast<unsigned>(std::atoi(argv[4]))
                                          : std::max(1u, std::thread::hardware_concurrency());
        const int spp = argc > 5 ? std::atoi(argv[5]) : 16;
        const bool importance = argc <= 6 || std::string(argv[6]) != "cosine";
        Model model = open_model(argv[1]);
        const size_t dim = gpb_model_latent_dim(model.get());
        const size_t count = gpb_model_material_count(model.get());

        // Materials: the first three training points and the midpoints between them.
        std::vector<std::vector<double>> points;
        for (size_t i = 0; i < std::min<size_t>(count, 3); ++i) {
            std::vector<double> p(dim);
            check(gpb_model_latent_point(model.get(), i, p.data(), dim), "gpb_model_latent_point");
            points.push_back(p);
        }
        const size_t training = points.size();
        for (size_t i = 0; i + 1 < training; ++i) {
            std::vector<double> mid(dim);
            for (size_t k = 0; k < dim; ++k) mid[k] = 0.5 * (points[i][k] + points[i + 1][k]);
            points.push_back(mid);
        }
        std::vector<Material> materials;
        for (const auto &p : points) materials.push_back(make_material(model.get(), p));
        // The materials keep the model alive; release our reference early to show it.
        model.reset();

        const int spheres = static_cast<int>(materials.size());
        const int cell = width / spheres;
        const int height = cell;
        const std::array<Light, 2> lights{{{normalize({-0.5f, 0.6f, 0.8f}), 3.0f},
                                           {normalize({0.7f, 0.2f, 0.4f}), 1.2f}}};
        const Vec3 view{0.0f, 0.0f, 1.0f};  // orthographic camera looking down -z
        std::vector<float> radiance(static_cast<size_t>(width) * height * 3, 0.0f);

        auto render_rows = [&](int first, int step) {
            for (int y = first; y < height; y += step) {
                for (int x = 0; x < width; ++x) {
                    const int s = x / cell;
                    if (s >= spheres) continue;
                    // Sphere of radius 0.45 cell centred in its cell; 2x2 supersampling.
                    Vec3 sum{0, 0, 0};
                    for (int sy = 0; sy < 2; ++sy) {
                        for (int sx = 0; sx < 2; ++sx) {
                            const float u = ((x - s * cell) + 0.25f + 0.5f * sx) / cell * 2.0f - 1.0f;
                            const float v = 1.0f - (y + 0.25f + 0.5f * sy) / cell * 2.0f;
                            const float r2 = (u * u + v * v) / (0.9f * 0.9f);
                            if (r2 >= 1.0f) continue;
                            const Vec3 n{u / 0.9f, v / 0.9f, std::sqrt(1.0f - r2)};
                            const Vec3 t = normalize(cross({0.0f, 1.0f, 0.0f}, n));
                            const Vec3 b = cross(n, t);
                            const Vec3 wo = to_local(view, t, b, n);
                            for (const Light &light : lights) {
                                const Vec3 wi = to_local(light.direction, t, b, n);
                                if (wi[2] <= 0.0f) continue;
                                float f[3];
                                gpb_material_eval(materials[s].get(), wo.data(), wi.data(), f);
                                for (int c = 0; c < 3; ++c) sum[c] += f[c] * wi[2] * light.intensity;
                            }
                            // The sky: spp samples, weight = f cos / pdf.
                            Rng rng{static_cast<uint32_t>((y * width + x) * 4 + sy * 2 + sx) * 2654435761u + 1u};
                            for (int k = 0; k < spp; ++k) {
                                const float u[2] = {rng.next(), rng.next()};
                                float wi[3], pdf = 0.0f, weight[3];
                                if (importance) {
                                    // Only NULL pointers fail; a worker thread must not throw.
                                    if (gpb_material_sample(materials[s].get(), wo.data(), u, wi, &pdf, weight) != GPB_OK)
                                        pdf = 0.0f;
                                } else {
                                    const float r = std::sqrt(u[0]), phi = 6.2831853f * u[1];
                                    wi[0] = r * std::cos(phi);
                                    wi[1] = r * std::sin(phi);
                                    wi[2] = std::sqrt(std::max(0.0f, 1.0f - u[0]));
                                    pdf = wi[2] / 3.14159265f;
                                    float f[3];
                                    gpb_material_eval(materials[s].get(), wo.data(), wi, f);
                                    for (int c = 0; c < 3; ++c) weight[c] = pdf > 0 ? f[c] * wi[2] / pdf : 0.0f;
                                }
                                if (!(pdf > 0.0f)) continue;
                                const Vec3 world{wi[0] * t[0] + wi[1] * b[0] + wi[2] * n[0],
                                                 wi[0] * t[1] + wi[1] * b[1] + wi[2] * n[1],
                                                 wi[0] * t[2] + wi[1] * b[2] + wi[2] * n[2]};
                                const float l = sky(world) / static_cast<float>(spp);
                                for (int c = 0; c < 3; ++c) sum[c] += weight[c] * l;
                            }
                        }
                    }
                    for (int c = 0; c < 3; ++c) radiance[(static_cast<size_t>(y) * width + x) * 3 + c] = sum[c] / 4.0f;
                }
            }
        };
        std::vector<std::thread> pool;
        for (unsigned k = 0; k < threads; ++k) pool.emplace_back(render_rows, static_cast<int>(k), static_cast<int>(threads));
        for (auto &t : pool) t.join();

        std::ofstream out(argv[2], std::ios::binary);
        out << "P6\n" << width << " " << height << "\n255\n";
        for (float value : radiance) {
            const float mapped = value / (1.0f + value);  // Reinhard
            const float srgb = std::pow(std::clamp(mapped, 0.0f, 1.0f), 1.0f / 2.2f);
            out.put(static_cast<char>(static_cast<unsigned char>(std::lround(srgb * 255.0f))));
        }
        if (!out) throw std::runtime_error(std::string("cannot write ") + argv[2]);
        std::printf("rendered %d spheres (%d training, %d between) at %dx%d, %d %s sky samples, with %u threads to %s\n",
                    spheres, static_cast<int>(training), spheres - static_cast<int>(training), width, height, spp,
                    importance ? "importance" : "cosine", threads, argv[2]);
        return 0;
    } catch (const std::exception &e) {
        std::fprintf(stderr, "render: %s\n", e.what());
        return 1;
    }
}
