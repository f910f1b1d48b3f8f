"""What Python costs: Material.eval on 10⁶ direction pairs from numpy against libgpbrdf's
eval_batch called on the same arrays through ctypes, in the same process, alternated, medians
of 5 rounds each. The ratio is asserted (≤ 1.5, the package's promise); the times are printed,
never asserted, since the machine is shared."""

import time

import numpy as np

import gpbrdf
from conftest import directions


def test_numpy_eval_costs_at_most_one_and_a_half_c_batches(database, c_api):
    _, model_path, _ = database
    model = gpbrdf.Model(model_path)
    latent = 0.5 * (model.latent[0] + model.latent[2])
    m = model.material(latent=latent)
    c = c_api.material(model_path, latent)
    n = 1_000_000
    wi, wo = directions(n, 11), directions(n, 12)
    python, native = [], []
    for _ in range(5):
        t = time.perf_counter()
        a = m.eval(wo, wi)
        python.append(time.perf_counter() - t)
        t = time.perf_counter()
        b = c_api.eval(c, wo, wi)
        native.append(time.perf_counter() - t)
    assert np.array_equal(a, b)
    ratio = np.median(python) / np.median(native)
    print(f"Material.eval {np.median(python) * 1e3:.1f} ms, C eval_batch {np.median(native) * 1e3:.1f} ms "
          f"for {n} pairs: ratio {ratio:.3f}")
    c_api.lib.gpb_material_free(c)
    assert ratio <= 1.5
