// What a C++ renderer pays for libgpbrdf, as ratios to its own nearest-bin MERL lookup measured
// in the same run (docs/PERFORMANCE.md's speed table). The baseline is what an outside client writes: the
// MERL reference reader's formulas (acos/atan2 half-difference angles, in double) over its own
// fp32, channel-interleaved copy of a `.binary` table. Each measure runs over the same random
// direction pairs, ROUNDS times interleaved; medians are reported.
//
//   bench MODEL.gpb MATERIAL.binary [PAIRS] [ROUNDS] [OTHER_MODEL.gpb ...]
//
// MATERIAL.binary should be one of the model's inputs (matched by file name): the model is then
// also evaluated at that material's latent point and compared with the client's lookup.
//
// Each OTHER_MODEL.gpb (fitted on the same inputs, e.g. a basis twin of MODEL written by
// `gp-train convert MODEL.gpb --out B.gpb --basis K`) gets its default material (GPB_BAKE_NONE)
// at the same latent point, timed one call a pair and through eval_batch in the same rounds as
// the rest (its ratio: the median over rounds of each round's ratio to the client's lookup);
// its file size and full-bake time; and its error against MODEL's default material over the
// same pairs, at that point and at MATERIAL's latent point, with the library's error bounds.
//
// Build (from the repository root, after `cargo build --release -p gp-ffi`):
//   c++ -std=c++17 -O2 -pthread -Iinclude examples/cpp-bench/bench.cpp
//       target/release/libgpbrdf.a -ldl -lm -o bench
#include "gpbrdf.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace {

using Vec3 = std::array<float, 3>;
using Clock = std::chrono::steady_clock;

using gpb::check;
using gpb::Material;
using gpb::Model;
using gpb::open_model;

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// The client's table: the MERL `.binary` layout read by hand, scaled, stored fp32 interleaved.
struct MerlTable {
    int n_th = 0, n_td = 0, n_pd = 0;
    std::vector<float> rgb;  // [bin * 3 + c]

    static MerlTable read(const char *path) {
        std::ifstream in(path, std::ios::binary);
        if (!in) throw std::runtime_error(std::string("cannot open ") + path);
        int32_t dims[3];
        in.read(reinterpret_cast<char *>(dims), sizeof dims);
        if (!in || dims[0] <= 0 || dims[1] <= 0 || dims[2] <= 0 || dims[0] > 1024 || dims[1] > 1024 ||
            dims[2] > 2048)
            throw std::runtime_error(std::string(path) + ": bad dimensions");
        MerlTable t;
        t.n_th = dims[0];
        t.n_td = dims[1];
        t.n_pd = dims[2];
        const size_t bins = size_t(dims[0]) * dims[1] * dims[2];
        std::vector<double> planar(3 * bins);
        in.read(reinterpret_cast<char *>(planar.data()), std::streamsize(planar.size() * sizeof(double)));
        if (!in) throw std::runtime_error(std::string(path) + ": truncated");
        const double scale[3] = {1.0 / 1500.0, 1.15 / 1500.0, 1.66 / 1500.0};
        t.rgb.resize(3 * bins);
        for (size_t b = 0; b < bins; ++b)
            for (int c = 0; c < 3; ++c) t.rgb[b * 3 + c] = float(planar[c * bins + b] * scale[c]);
        return t;
    }

    size_t bins() const { return size_t(n_th) * n_td * n_pd; }

    // The reference reader: half vector, θh = acos, φh = atan2, ωi rotated by −φh about the
    // normal and −θh about the binormal, θd = acos, φd = atan2; then its index formulas.
    // ωo first, as gpb_material_eval takes them.
    void lookup(const Vec3 &wo, const Vec3 &wi, float out[3]) const {
        double h[3] = {double(wi[0]) + wo[0], double(wi[1]) + wo[1], double(wi[2]) + wo[2]};
        double hl = std::sqrt(h[0] * h[0] + h[1] * h[1] + h[2] * h[2]);
        for (double &x : h) x /= hl;
        double theta_h = std::acos(std::clamp(h[2], -1.0, 1.0));
        double phi_h = std::atan2(h[1], h[0]);
        double cp = std::cos(-phi_h), sp = std::sin(-phi_h);
        double t[3] = {wi[0] * cp - wi[1] * sp, wi[0] * sp + wi[1] * cp, double(wi[2])};
        double ct = std::cos(-theta_h), st = std::sin(-theta_h);
        double d[3] = {t[0] * ct + t[2] * st, t[1], -t[0] * st + t[2] * ct};
        double theta_d = std::acos(std::clamp(d[2], -1.0, 1.0));
        double phi_d = std::atan2(d[1], d[0]);
        int ith = 0;
        if (theta_h > 0.0) ith = std::clamp(int(std::sqrt(theta_h / (M_PI / 2) * n_th * n_th)), 0, n_th - 1);
        int itd = std::clamp(int(theta_d / (M_PI / 2) * n_td), 0, n_td - 1);
        if (phi_d < 0.0) phi_d += M_PI;
        int ipd = std::clamp(int(phi_d / M_PI * n_pd), 0, n_pd - 1);
        const float *v = &rgb[((size_t(ith) * n_td + itd) * n_pd + ipd) * 3];
        out[0] = v[0];
        out[1] = v[1];
        out[2] = v[2];
    }
};

struct Pairs {
    std::vector<Vec3> wi, wo;
};

// Uniform directions on the upper hemisphere, both of a pair.
Pairs random_pairs(size_t n, uint32_t seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    auto hemisphere = [&] {
        float z = std::max(u(rng), 1e-3f), phi = 2.0f * float(M_PI) * u(rng);
        float r = std::sqrt(std::max(0.0f, 1.0f - z * z));
        return Vec3{r * std::cos(phi), r * std::sin(phi), z};
    };
    Pairs p;
    for (size_t k = 0; k < n; ++k) {
        p.wi.push_back(hemisphere());
        p.wo.push_back(hemisphere());
    }
    return p;
}

Material make_material(const GpbModel *model, const std::vector<double> &latent, uint32_t bake) {
    GpbMaterialOptions options = gpb_material_options_default();
    options.bake = bake;
    GpbMaterial *raw = nullptr;
    check(gpb_material_new(model, latent.data(), latent.size(), &options, &raw), "gpb_material_new");
    return Material(raw);
}

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
}

// A 256² sphere under one light, as a first frame would read the material: seconds.
double sphere_image(const GpbMaterial *m, float &sink) {
    const int size = 256;
    const Vec3 light = {0.48f, 0.36f, 0.8f};
    auto start = Clock::now();
    for (int y = 0; y < size; ++y) {
        for (int x = 0; x < size; ++x) {
            float px = (x + 0.5f) / size * 2 - 1, py = 1 - (y + 0.5f) / size * 2;
            float r2 = px * px + py * py;
            if (r2 >= 1) continue;
            // Normal n = (px, py, pz), view (0, 0, 1): the shading frame from n.
            Vec3 n = {px, py, std::sqrt(1 - r2)};
            Vec3 t = std::fabs(n[0]) < 0.9f ? Vec3{0, -n[2], n[1]} : Vec3{-n[2], 0, n[0]};
            float tl = std::sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]);
            for (float &c : t) c /= tl;
            Vec3 b = {n[1] * t[2] - n[2] * t[1], n[2] * t[0] - n[0] * t[2], n[0] * t[1] - n[1] * t[0]};
            auto local = [&](const Vec3 &v) {
                return Vec3{v[0] * t[0] + v[1] * t[1] + v[2] * t[2], v[0] * b[0] + v[1] * b[1] + v[2] * b[2],
                            v[0] * n[0] + v[1] * n[1] + v[2] * n[2]};
            };
            Vec3 wo = local({0, 0, 1}), wi = local(light);
            float rgb[3];
            gpb_material_eval(m, wo.data(), wi.data(), rgb);
            sink += rgb[0] + rgb[1] + rgb[2];
        }
    }
    return seconds_since(start);
}

// The memory limit of an unbaked lookup: summing one random block of 3·N floats (what the
// dense kernel reads per bin) out of an N × D × 4-byte buffer, without any geometry: ns each.
double block_read_ns(size_t n_rows, size_t bins, size_t lookups, int rounds, float &sink) {
    const size_t block = 3 * n_rows;
    std::vector<float> buffer(block * bins, 1.0f);
    std::mt19937_64 rng(3);
    std::vector<size_t> at(lookups);
    for (auto &b : at) b = rng() % bins;
    std::vector<double> times;
    for (int r = 0; r < rounds; ++r) {
        auto start = Clock::now();
        for (size_t b : at) {
            const float *p = &buffer[b * block];
            float acc[4] = {0, 0, 0, 0};
            for (size_t k = 0; k + 4 <= block; k += 4)
                for (int l = 0; l < 4; ++l) acc[l] += p[k + l];
            sink += acc[0] + acc[1] + acc[2] + acc[3];
        }
        times.push_back(seconds_since(start) / lookups * 1e9);
    }
    std::sort(times.begin(), times.end());
    return times[times.size() / 2];
}

// Read bandwidth of all hardware threads (as many as a full bake uses) streaming `buffer` (far
// larger than the caches), each its own part, once: bytes/s.
double read_bandwidth(const std::vector<float> &buffer, float &sink) {
    const unsigned threads = std::max(1u, std::min(16u, std::thread::hardware_concurrency()));
    std::vector<float> sums(threads, 0.0f);
    auto start = Clock::now();
    std::vector<std::thread> pool;
    for (unsigned t = 0; t < threads; ++t) {
        pool.emplace_back([&, t] {
            const size_t begin = buffer.size() / threads * t, end = buffer.size() / threads * (t + 1);
            float acc[8] = {0, 0, 0, 0, 0, 0, 0, 0};
            for (size_t k = begin; k + 8 <= end; k += 8)
                for (int l = 0; l < 8; ++l) acc[l] += buffer[k + l];
            for (float a : acc) sums[t] += a;
        });
    }
    for (auto &th : pool) th.join();
    double s = seconds_since(start);
    for (float a : sums) sink += a;
    return buffer.size() * sizeof(float) / s;
}

std::string file_name(const std::string &path) {
    size_t slash = path.find_last_of('/');
    return slash == std::string::npos ? path : path.substr(slash + 1);
}

std::string stem(const std::string &path) {
    std::string name = file_name(path);
    size_t dot = name.rfind('.');
    return dot == std::string::npos ? name : name.substr(0, dot);
}

uint64_t file_size(const char *path) {
    std::ifstream in(path, std::ios::binary | std::ios::ate);
    if (!in) throw std::runtime_error(std::string("cannot open ") + path);
    return uint64_t(in.tellg());
}

std::array<size_t, 3> table_shape(const GpbModel *model) {
    std::array<size_t, 3> shape{};
    check(gpb_model_table_shape(model, shape.data()), "gpb_model_table_shape");
    return shape;
}

// How far `approx` is from `exact` over the pairs, all channels pooled (a = exact, ã = approx):
// rms = sqrt(Σ(ã − a)² / Σa²), max = max |ã − a| / max(|a|, 1e-3 · mean |a|).
struct Errors {
    double rms = 0, max = 0;
};

Errors relative_errors(const GpbMaterial *approx, const GpbMaterial *exact, const Pairs &pairs) {
    const size_t n = pairs.wi.size();
    std::vector<float> a(3 * n), d(3 * n);
    double sum_d2 = 0, sum_a2 = 0, sum_abs = 0;
    for (size_t k = 0; k < n; ++k) {
        float want[3], got[3];
        gpb_material_eval(exact, pairs.wo[k].data(), pairs.wi[k].data(), want);
        gpb_material_eval(approx, pairs.wo[k].data(), pairs.wi[k].data(), got);
        for (int c = 0; c < 3; ++c) {
            const double diff = double(got[c]) - double(want[c]);
            a[3 * k + c] = want[c];
            d[3 * k + c] = float(diff);
            sum_d2 += diff * diff;
            sum_a2 += double(want[c]) * want[c];
            sum_abs += std::fabs(double(want[c]));
        }
    }
    auto ratio = [](double num, double den) { return den > 0 ? num / den : num > 0 ? HUGE_VAL : 0.0; };
    const double floor = 1e-3 * sum_abs / double(3 * n);
    Errors e;
    e.rms = std::sqrt(ratio(sum_d2, sum_a2));
    for (size_t j = 0; j < 3 * n; ++j)
        e.max = std::max(e.max, ratio(std::fabs(double(d[j])), std::max(std::fabs(double(a[j])), floor)));
    return e;
}

// An extra model, its default material at the measured point and what is reported of it.
struct Other {
    std::string name;
    uint64_t bytes = 0;
    Model model;
    Material none;
    std::vector<double> bake_times;
    Errors interior, training;
    double bound_rms[2] = {0, 0}, bound_max[2] = {0, 0};  // interior, training
};

}  // namespace

int main(int argc, char **argv) {
    if (argc < 3) {
        std::fprintf(stderr, "usage: %s MODEL.gpb MATERIAL.binary [PAIRS] [ROUNDS] [OTHER_MODEL.gpb ...]\n",
                     argv[0]);
        return 2;
    }
    try {
        const size_t n_pairs = argc > 3 ? std::strtoul(argv[3], nullptr, 10) : 65536;
        const int rounds = argc > 4 ? std::atoi(argv[4]) : 9;
        if (n_pairs == 0 || rounds <= 0) throw std::runtime_error("PAIRS and ROUNDS must be positive");
        const Model model = open_model(argv[1]);
        const MerlTable table = MerlTable::read(argv[2]);
        const size_t dim = gpb_model_latent_dim(model.get());
        const size_t count = gpb_model_material_count(model.get());

        // The latent point of the named material, else the midpoint of the first two.
        std::vector<double> latent(dim), other(dim);
        int index = -1;
        for (size_t i = 0; i < count; ++i)
            if (stem(argv[2]) == gpb_model_material_name(model.get(), i)) index = int(i);
        check(gpb_model_latent_point(model.get(), index < 0 ? 0 : size_t(index), latent.data(), dim),
              "gpb_model_latent_point");
        check(gpb_model_latent_point(model.get(), count > 1 ? 1 : 0, other.data(), dim), "gpb_model_latent_point");
        std::vector<double> between(dim);
        for (size_t k = 0; k < dim; ++k) between[k] = 0.5 * (latent[k] + other[k]);

        const Pairs pairs = random_pairs(n_pairs, 1);
        float sink = 0;

        // Agreement at the training point: the model against the client's own lookup.
        Material exact;
        if (index >= 0) {
            exact = make_material(model.get(), latent, GPB_BAKE_NONE);
            size_t compared = 0, differing = 0;
            double worst = 0;
            for (size_t k = 0; k < n_pairs; ++k) {
                float want[3], got[3];
                table.lookup(pairs.wo[k], pairs.wi[k], want);
                gpb_material_eval(exact.get(), pairs.wo[k].data(), pairs.wi[k].data(), got);
                for (int c = 0; c < 3; ++c) {
                    if (want[c] < 0) continue;  // missing in the table
                    ++compared;
                    double e = std::fabs(got[c] - want[c]) / std::max(double(want[c]), 1e-4);
                    if (e > 1e-5) ++differing;
                    worst = std::max(worst, e);
                }
            }
            std::printf("agreement at %s's latent point: %zu of %zu values differ by more than 1e-5 relative "
                        "(largest %.2e)\n",
                        argv[2], differing, compared, worst);
        }

        Material none = make_material(model.get(), between, GPB_BAKE_NONE);
        // The first full bake also maps the model's pages in; later ones are timed below.
        Material full = make_material(model.get(), between, GPB_BAKE_FULL);
        float u[2] = {0.3f, 0.7f}, wi[3], pdf, weight[3];
        auto t_sampler = Clock::now();
        check(gpb_material_sample(none.get(), pairs.wo[0].data(), u, wi, &pdf, weight), "gpb_material_sample");
        const double sampler_none = seconds_since(t_sampler);
        t_sampler = Clock::now();
        check(gpb_material_sample(full.get(), pairs.wo[0].data(), u, wi, &pdf, weight), "gpb_material_sample");
        const double sampler_full = seconds_since(t_sampler);

        // The other models: their default materials at the same points, against the main one's.
        std::vector<Other> others(size_t(std::max(argc - 5, 0)));
        for (size_t o = 0; o < others.size(); ++o) {
            const char *path = argv[5 + o];
            Other &x = others[o];
            x.name = file_name(path);
            x.bytes = file_size(path);
            x.model = open_model(path);
            if (gpb_model_latent_dim(x.model.get()) != dim)
                throw std::runtime_error(std::string(path) + ": another latent dimension than " + argv[1]);
            if (table_shape(x.model.get()) != table_shape(model.get()))
                throw std::runtime_error(std::string(path) + ": another table shape than " + argv[1]);
            x.none = make_material(x.model.get(), between, GPB_BAKE_NONE);
            x.interior = relative_errors(x.none.get(), none.get(), pairs);
            x.bound_rms[0] = gpb_material_error_bound_rms(x.none.get());
            x.bound_max[0] = gpb_material_error_bound_max(x.none.get());
            if (index >= 0) {
                Material at_training = make_material(x.model.get(), latent, GPB_BAKE_NONE);
                x.training = relative_errors(at_training.get(), exact.get(), pairs);
                x.bound_rms[1] = gpb_material_error_bound_rms(at_training.get());
                x.bound_max[1] = gpb_material_error_bound_max(at_training.get());
            }
            // As for the main model: the first full bake maps the model's pages in.
            make_material(x.model.get(), between, GPB_BAKE_FULL);
        }

        std::vector<std::array<float, 2>> us(n_pairs);
        {
            std::mt19937 rng(2);
            std::uniform_real_distribution<float> d(0.0f, 1.0f);
            for (auto &x : us) x = {d(rng), d(rng)};
        }
        std::vector<Vec3> batch(64), batch_wi(64), batch_weight(64);
        std::vector<float> batch_pdf(64);
        using Measure = std::pair<std::string, std::function<void(size_t)>>;
        std::vector<Measure> measures = {
            {"client MERL nearest (fp32 interleaved)",
             [&](size_t k) {
                 float rgb[3];
                 table.lookup(pairs.wo[k], pairs.wi[k], rgb);
                 sink += rgb[0];
             }},
            {"eval, GPB_BAKE_NONE (all rows)",
             [&](size_t k) {
                 float rgb[3];
                 gpb_material_eval(none.get(), pairs.wo[k].data(), pairs.wi[k].data(), rgb);
                 sink += rgb[0];
             }},
            {"eval_batch of 64, GPB_BAKE_NONE",
             [&](size_t k) {
                 if (k % 64 != 0) return;
                 const size_t n = std::min<size_t>(64, n_pairs - k);
                 gpb_material_eval_batch(none.get(), n, pairs.wo[k].data(), pairs.wi[k].data(), batch[0].data());
                 sink += batch[0][0];
             }},
            {"eval, GPB_BAKE_FULL",
             [&](size_t k) {
                 float rgb[3];
                 gpb_material_eval(full.get(), pairs.wo[k].data(), pairs.wi[k].data(), rgb);
                 sink += rgb[0];
             }},
            {"sample, GPB_BAKE_NONE",
             [&](size_t k) {
                 gpb_material_sample(none.get(), pairs.wo[k].data(), us[k].data(), wi, &pdf, weight);
                 sink += pdf;
             }},
            {"sample, GPB_BAKE_FULL",
             [&](size_t k) {
                 gpb_material_sample(full.get(), pairs.wo[k].data(), us[k].data(), wi, &pdf, weight);
                 sink += pdf;
             }},
            {"pdf, GPB_BAKE_FULL",
             [&](size_t k) { sink += gpb_material_pdf(full.get(), pairs.wo[k].data(), pairs.wi[k].data()); }},
            // The batch calls over the same rows, 64 at a time (as eval_batch): per row.
            {"sample_batch of 64, GPB_BAKE_NONE",
             [&](size_t k) {
                 if (k % 64 != 0) return;
                 const size_t n = std::min<size_t>(64, n_pairs - k);
                 gpb_material_sample_batch(none.get(), n, pairs.wo[k].data(), us[k].data(), batch_wi[0].data(),
                                           batch_pdf.data(), batch_weight[0].data());
                 sink += batch_pdf[0];
             }},
            {"sample_batch of 64, GPB_BAKE_FULL",
             [&](size_t k) {
                 if (k % 64 != 0) return;
                 const size_t n = std::min<size_t>(64, n_pairs - k);
                 gpb_material_sample_batch(full.get(), n, pairs.wo[k].data(), us[k].data(), batch_wi[0].data(),
                                           batch_pdf.data(), batch_weight[0].data());
                 sink += batch_pdf[0];
             }},
            {"pdf_batch of 64, GPB_BAKE_FULL",
             [&](size_t k) {
                 if (k % 64 != 0) return;
                 const size_t n = std::min<size_t>(64, n_pairs - k);
                 gpb_material_pdf_batch(full.get(), n, pairs.wo[k].data(), pairs.wi[k].data(), batch_pdf.data());
                 sink += batch_pdf[0];
             }},
        };
        const size_t main_measures = measures.size();
        for (const Other &x : others) {
            const GpbMaterial *m = x.none.get();
            measures.push_back({x.name + ": eval, GPB_BAKE_NONE", [&, m](size_t k) {
                                    float rgb[3];
                                    gpb_material_eval(m, pairs.wo[k].data(), pairs.wi[k].data(), rgb);
                                    sink += rgb[0];
                                }});
            measures.push_back({x.name + ": eval_batch of 64, GPB_BAKE_NONE", [&, m](size_t k) {
                                    if (k % 64 != 0) return;
                                    const size_t n = std::min<size_t>(64, n_pairs - k);
                                    gpb_material_eval_batch(m, n, pairs.wo[k].data(), pairs.wi[k].data(),
                                                            batch[0].data());
                                    sink += batch[0][0];
                                }});
        }
        std::vector<std::vector<double>> times(measures.size());
        for (int r = 0; r < rounds; ++r) {
            for (size_t m = 0; m < measures.size(); ++m) {
                auto start = Clock::now();
                for (size_t k = 0; k < n_pairs; ++k) measures[m].second(k);
                times[m].push_back(seconds_since(start) / n_pairs * 1e9);
            }
        }
        std::vector<double> ns, ratios;
        for (size_t m = 0; m < measures.size(); ++m) {
            ns.push_back(median(times[m]));
            if (m < main_measures) {
                ratios.push_back(ns[m] / ns[0]);
            } else {
                std::vector<double> per_round;
                for (int r = 0; r < rounds; ++r) per_round.push_back(times[m][r] / times[0][r]);
                ratios.push_back(median(per_round));
            }
        }

        // First frame: a 256² sphere with a lazy material, and with a full bake before it.
        // Each round also measures the bandwidth, so that the bake's ratio to it compares times
        // taken under the same load of this (possibly shared) machine.
        std::vector<double> lazy_times, full_times, bake_times, bandwidths;
        const std::vector<float> stream(size_t(64) << 20, 1.0f);  // 256 MB
        for (int r = 0; r < std::max(rounds, 3); ++r) {
            bandwidths.push_back(read_bandwidth(stream, sink));
            auto start = Clock::now();
            Material lazy = make_material(model.get(), between, GPB_BAKE_LAZY);
            sphere_image(lazy.get(), sink);
            lazy_times.push_back(seconds_since(start));
            start = Clock::now();
            Material baked = make_material(model.get(), between, GPB_BAKE_FULL);
            bake_times.push_back(seconds_since(start));
            sphere_image(baked.get(), sink);
            full_times.push_back(seconds_since(start));
            for (Other &x : others) {
                auto t = Clock::now();
                make_material(x.model.get(), between, GPB_BAKE_FULL);
                x.bake_times.push_back(seconds_since(t));
            }
        }
        const double bake_full = median(bake_times);
        const double bandwidth = median(bandwidths);
        const double block_ns = block_read_ns(count, table.bins(), n_pairs, rounds, sink);
        const double stream_bytes = double(count) * 3.0 * double(table.bins()) * 4.0;

        std::printf("%zu materials, d = %zu, table %dx%dx%d, %zu random pairs, median of %d rounds\n", count, dim,
                    table.n_th, table.n_td, table.n_pd, n_pairs, rounds);
        int width = 42;
        for (const Measure &m : measures) width = std::max(width, int(m.first.size()));
        std::printf("%-*s %10s %10s\n", width, "measure", "ns", "x MERL");
        for (size_t m = 0; m < measures.size(); ++m)
            std::printf("%-*s %10.1f %10.2f\n", width, measures[m].first.c_str(), ns[m], ratios[m]);
        std::printf("memory limit of an unbaked lookup (one random %u-float block, no geometry): %.1f ns; "
                    "eval, GPB_BAKE_NONE = %.2f x that, %.2f x (that + the client's lookup)\n",
                    unsigned(3 * count), block_ns, ns[1] / block_ns, ns[1] / (block_ns + ns[0]));
        std::printf("sample = %.2f x its material's eval (GPB_BAKE_NONE), %.2f x (GPB_BAKE_FULL)\n", ns[4] / ns[1],
                    ns[5] / ns[3]);
        std::printf("batch = per-element loop x: sample_batch %.2f (GPB_BAKE_NONE), %.2f (GPB_BAKE_FULL); "
                    "pdf_batch %.2f (GPB_BAKE_FULL)\n",
                    ns[7] / ns[4], ns[8] / ns[5], ns[9] / ns[6]);
        std::printf("sampler build on first sample: %.1f ms (GPB_BAKE_NONE), %.1f ms (GPB_BAKE_FULL)\n",
                    sampler_none * 1e3, sampler_full * 1e3);
        std::printf("full bake %.1f ms; read bandwidth (all threads) %.2f GB/s, N x D x 4 bytes = %.0f MB in %.1f ms: "
                    "bake = %.2f x the bandwidth limit\n",
                    bake_full * 1e3, bandwidth / 1e9, stream_bytes / 1e6, stream_bytes / bandwidth * 1e3,
                    bake_full / (stream_bytes / bandwidth));
        std::printf("first 256^2 sphere: lazy %.1f ms, full bake + render %.1f ms: lazy = %.0f %%\n",
                    median(lazy_times) * 1e3, median(full_times) * 1e3,
                    100.0 * median(lazy_times) / median(full_times));
        if (!others.empty()) {
            const std::string main_name = file_name(argv[1]);
            std::printf("other models: x MERL in their rows above = the median over rounds of each round's ratio\n");
            std::printf("errors of their default material (a~) against %s's (a) over the same pairs, channels "
                        "pooled:\n  rel rms = sqrt(sum (a~ - a)^2 / sum a^2), rel max = max |a~ - a| / max(|a|, "
                        "1e-3 mean |a|)\n  interior = the point measured above, training = %s's latent point; "
                        "bound rms/max = the library's gpb_material_error_bound_rms/_max (data space)\n",
                        main_name.c_str(), file_name(argv[2]).c_str());
            std::printf("%-30s %12s %10s %-9s %10s %10s %10s %10s\n", "model", "bytes", "bake ms", "point",
                        "rel rms", "rel max", "bound rms", "bound max");
            std::printf("%-30s %12llu %10.2f %s\n", main_name.c_str(),
                        static_cast<unsigned long long>(file_size(argv[1])), bake_full * 1e3, "(main)");
            for (const Other &x : others) {
                for (int p = 0; p < (index >= 0 ? 2 : 1); ++p) {
                    const Errors &e = p == 0 ? x.interior : x.training;
                    std::printf("%-30s %12llu %10.2f %-9s %10.2e %10.2e %10.2e %10.2e\n", x.name.c_str(),
                                static_cast<unsigned long long>(x.bytes), median(x.bake_times) * 1e3,
                                p == 0 ? "interior" : "training", e.rms, e.max, x.bound_rms[p], x.bound_max[p]);
                }
            }
        }
        if (sink == 12345.678f) std::printf("(sink)\n");
        return 0;
    } catch (const std::exception &e) {
        std::fprintf(stderr, "error: %s\n", e.what());
        return 1;
    }
}
