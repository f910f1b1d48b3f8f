"""The numpy API against libgpbrdf's C API (through ctypes) and against the files."""

import gc
import os
import pathlib
import tempfile

import numpy as np
import pytest

import gpbrdf
from conftest import directions


def bits(a):
    return np.ascontiguousarray(a, dtype=np.float32).view(np.uint32)


def test_model_properties(database):
    db, model_path, _ = database
    model = gpbrdf.Model(model_path)
    assert model.latent_dim == 2
    assert model.latent.shape == (6, 2) and model.latent.dtype == np.float64
    assert sorted(model.names) == sorted(p.stem for p in db.glob("*.binary"))
    assert model.attachment_names == ["albedo"]
    assert model.table_shape == (16, 16, 32)


@pytest.mark.parametrize("bake", ["none", "full", "lazy"])
def test_eval_sample_pdf_equal_the_c_api_bit_for_bit(database, c_api, bake):
    _, model_path, _ = database
    model = gpbrdf.Model(model_path)
    latent = 0.5 * (model.latent[0] + model.latent[3]) + 0.1
    m = model.material(latent=latent, bake=bake)
    c = c_api.material(model_path, latent, bake)
    wi, wo = directions(4000, 1), directions(4000, 2)
    assert np.array_equal(bits(m.eval(wo, wi)), bits(c_api.eval(c, wo, wi)))
    # f64 input gives the same as its f32 rounding.
    assert np.array_equal(bits(m.eval(wo, wi.astype(np.float64))), bits(c_api.eval(c, wo, wi)))
    u = np.random.default_rng(3).random((2000, 2), dtype=np.float32)
    got, want = m.sample(wo[:2000], u), c_api.sample(c, wo[:2000], u)
    for g, w in zip(got, want):
        assert np.array_equal(bits(g), bits(w))
    assert np.array_equal(bits(m.pdf(wo[:2000], got[0])), bits(c_api.pdf(c, wo[:2000], got[0])))
    c_api.lib.gpb_material_free(c)


def in_plane_pairs(shape):
    """(wo, wi, bin of (wo, wi), bin of the swap) with wo = normal and wi tilted towards +x, y
    exactly 0: there φd is exactly 0, and the swapped pair's φd = π clamps into the last φd bin,
    so the two orders read different bins although a table is reciprocal. θd sits at bin
    centres and θh away from bin edges, so that the f32 angles land where the f64 ones do; wi
    stays above the horizon (θ = 2 θd < 1.5)."""
    n_th, n_td, n_pd = shape
    wo, wi, bins, swapped = [], [], [], []
    for k in range(n_td):
        half = (k + 0.5) / n_td * np.pi / 2  # θh = θd = θ/2
        u = np.sqrt(half / (np.pi / 2)) * n_th
        theta = 2 * half
        if theta >= 1.5 or not 0.02 < u % 1 < 0.98:
            continue
        wo.append([0.0, 0.0, 1.0])
        wi.append([np.sin(theta), 0.0, np.cos(theta)])
        bins.append((int(u), k, 0))
        swapped.append((int(u), k, n_pd - 1))
    return np.array(wo, np.float32), np.array(wi, np.float32), bins, swapped


@pytest.mark.parametrize("bake", ["none", "full", "lazy"])
def test_eval_takes_the_view_direction_first(database, c_api, bake):
    """Material.eval(wo, wi) and the C API's eval (ctypes) read the bin (wo, wi) names in the
    baked table, not the swapped pair's, at pairs where the two differ."""
    _, model_path, _ = database
    model = gpbrdf.Model(model_path)
    latent = 0.5 * (model.latent[0] + model.latent[2])
    m = model.material(latent=latent, bake=bake)
    table = np.maximum(m.bake(), 0.0)
    wo, wi, bins, swapped = in_plane_pairs(model.table_shape)
    assert len(bins) >= 6
    want = np.array([table[(slice(None),) + b] for b in bins])
    other = np.array([table[(slice(None),) + b] for b in swapped])
    assert (np.abs(want - other).max(axis=1) > 1e-6 * np.abs(want).max(axis=1)).sum() >= len(bins) // 2
    got = m.eval(wo, wi)
    assert np.allclose(got, want, rtol=1e-6, atol=0.0), (got, want)
    c = c_api.material(model_path, latent, bake)
    assert np.array_equal(bits(c_api.eval(c, wo, wi)), bits(got))
    c_api.lib.gpb_material_free(c)


def test_baked_materials_look_up_their_own_table(database):
    _, model_path, _ = database
    model = gpbrdf.Model(model_path)
    latent = model.latent[1] * 0.7
    plain = model.material(latent=latent)
    wi, wo = directions(3000, 4), directions(3000, 5)
    for bake in ("full", "lazy"):
        baked = model.material(latent=latent, bake=bake)
        assert np.allclose(baked.eval(wo, wi), plain.eval(wo, wi), rtol=1e-5, atol=1e-6)


def test_bake_equals_the_merl_file_libgpbrdf_writes(database, tmp_path):
    _, model_path, _ = database
    m = gpbrdf.Model(model_path).material(latent=[0.2, -0.1])
    table = m.bake()
    assert table.shape == (3, 16, 16, 32) and table.dtype == np.float32
    path = tmp_path / "baked.binary"
    m.write_merl(path)
    back = gpbrdf.read_merl(path)
    # The file stores f64 of the f32 values divided by the channel scales, and −1 where the
    # model has no data; read back, scaled.
    measured = table >= 0
    assert ((back >= 0) == measured).all()
    assert np.allclose(back[measured], table[measured], rtol=1e-6, atol=0.0)


def test_training_material_reproduces_its_file(database):
    db, model_path, _ = database
    model = gpbrdf.Model(model_path)
    name = model.names[2]
    table = gpbrdf.read_merl(db / f"{name}.binary")
    baked = model.material(name=name).bake()
    measured = table >= 0
    assert np.allclose(baked[measured], table[measured], rtol=1e-5, atol=1e-7)


def test_merl_round_trip(database, tmp_path):
    db, _, _ = database
    src = sorted(db.glob("*.binary"))[0]
    table = gpbrdf.read_merl(src)
    assert table.shape == (3, 16, 16, 32) and table.dtype == np.float64
    # The file's own bytes, decoded here: header of 3 int32, then channel-planar f64 × scales.
    raw = np.fromfile(src, dtype="<f8", offset=12).reshape(3, 16, 16, 32)
    scales = np.array([1 / 1500, 1.15 / 1500, 1.66 / 1500]).reshape(3, 1, 1, 1)
    assert np.array_equal(table, raw * scales)
    out = tmp_path / "copy.binary"
    gpbrdf.write_merl(out, table)
    again = gpbrdf.read_merl(out)
    assert np.allclose(again, table, rtol=1e-15, atol=0.0)
    assert ((again < 0) == (table < 0)).all()


def test_attachment_is_the_c_value_at_training_points(database):
    _, model_path, _ = database
    model = gpbrdf.Model(model_path)
    albedo = model.material(name=model.names[0]).attachment("albedo")
    assert albedo.shape == (48,) and (albedo >= 0).all()
    with pytest.raises(ValueError, match="no attachment named"):
        model.material(name=model.names[0]).attachment("nope")


def test_bad_input_raises_and_the_process_survives(database, tmp_path):
    _, model_path, _ = database
    with pytest.raises(OSError, match="missing.gpb"):
        gpbrdf.Model(tmp_path / "missing.gpb")
    not_a_model = tmp_path / "junk.gpb"
    not_a_model.write_bytes(b"GPBMODEL" + b"\0" * 100)
    with pytest.raises(ValueError):
        gpbrdf.Model(not_a_model)
    model = gpbrdf.Model(model_path)
    with pytest.raises(ValueError, match="no material named"):
        model.material(name="unobtainium")
    with pytest.raises(ValueError, match="latent"):
        model.material(latent=[0.1, 0.2, 0.3])
    with pytest.raises(ValueError):
        model.material(latent=[float("nan"), 0.0])
    with pytest.raises(ValueError, match="exactly one"):
        model.material()
    with pytest.raises(ValueError, match="bake"):
        model.material(latent=[0, 0], bake="sometimes")
    m = model.material(latent=[0.0, 0.0])
    with pytest.raises(ValueError, match=r"shape \(n, 3\)"):
        m.eval(np.zeros((4, 2)), np.zeros((4, 2)))
    with pytest.raises(ValueError, match="rows"):
        m.eval(np.zeros((4, 3)), np.zeros((5, 3)))
    bad = directions(8, 7)
    bad[3, 1] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        m.eval(bad, directions(8, 8))
    with pytest.raises(ValueError, match=r"shape \(n, 2\)"):
        m.sample(directions(4, 1), np.zeros((4, 3)))
    with pytest.raises(ValueError, match="theta_h"):
        gpbrdf.write_merl(tmp_path / "x.binary", np.zeros((2, 4, 4, 4)))
    # A model freed while its materials live: they keep working; the model says it is closed.
    model.close()
    del model
    gc.collect()
    rgb = m.eval(directions(10, 9), directions(10, 10))
    assert rgb.shape == (10, 3) and np.isfinite(rgb).all()
    closed = gpbrdf.Model(model_path)
    closed.close()
    with pytest.raises(ValueError, match="closed"):
        closed.names


def test_any_memory_layout_gives_the_same_values(database):
    """Fortran order, broadcasts, strided views and f64 copies of them: the same rows."""
    _, model_path, _ = database
    m = gpbrdf.Model(model_path).material(latent=[0.0, 0.1])
    wi, wo = directions(500, 13), directions(500, 14)
    want = m.eval(wo, wi)
    for layout in (np.asfortranarray, lambda a: a.astype(np.float64, order="F"),
                   lambda a: np.repeat(a, 2, axis=0)[::2], lambda a: a.astype(np.float64)):
        assert np.array_equal(m.eval(layout(wo), layout(wi)), want)
    one = np.broadcast_to(wo[0], (500, 3))
    assert np.array_equal(m.eval(one, wi), m.eval(np.ascontiguousarray(one), wi))
    assert np.array_equal(m.eval(one.astype(np.float64), wi), m.eval(np.ascontiguousarray(one), wi))


def test_single_rows_and_lists(database):
    _, model_path, _ = database
    m = gpbrdf.Model(model_path).material(latent=[0.0, 0.1])
    one = m.eval([0.2, -0.1, 0.97], [0.0, 0.3, 0.95])
    assert one.shape == (3,)
    many = m.eval(np.array([[0.2, -0.1, 0.97]]), np.array([[0.0, 0.3, 0.95]]))
    assert np.array_equal(one, many[0])
    wi, pdf, weight = m.sample([0.2, -0.1, 0.97], [0.3, 0.8])
    assert wi.shape == (3,) and pdf.shape == () and weight.shape == (3,)


def test_empty_batches(database):
    _, model_path, _ = database
    m = gpbrdf.Model(model_path).material(latent=[0.0, 0.1])
    for dtype in (np.float32, np.float64):
        none3, none2 = np.zeros((0, 3), dtype), np.zeros((0, 2), dtype)
        assert m.eval(none3, none3).shape == (0, 3)
        assert [a.shape for a in m.sample(none3, none2)] == [(0, 3), (0,), (0, 3)]
        assert m.pdf(none3, none3).shape == (0,)
    assert m.eval([], []).shape == (0, 3)


@pytest.mark.parametrize("bake", ["none", "lazy"])
def test_many_python_threads_share_one_material(database, bake):
    """The batch calls release the GIL, so threads really run at once; a LAZY material fills its
    table from all of them. The threads start together on the same pairs, so they meet in blocks
    another thread is filling. Every thread gets what one thread alone gets, value for value."""
    import threading

    _, model_path, _ = database
    model = gpbrdf.Model(model_path)
    latent = 0.4 * model.latent[2] - 0.3 * model.latent[5]
    alone = model.material(latent=latent, bake=bake)
    wi, wo = directions(20000, 100), directions(20000, 101)
    u = np.random.default_rng(102).random((20000, 2), dtype=np.float32)
    want_rgb, want_sample = alone.eval(wo, wi), alone.sample(wo, u)
    for round in range(20):
        shared = model.material(latent=latent, bake=bake)
        start, got, errors = threading.Barrier(4), [None] * 4, []

        def run(t):
            try:
                start.wait()
                got[t] = shared.eval(wo, wi) if t % 2 == 0 else shared.sample(wo, u)
            except Exception as e:  # noqa: BLE001 - reported below, with the thread's number
                errors.append((t, e))

        threads = [threading.Thread(target=run, args=(t,)) for t in range(4)]
        for th in threads:
            th.start()
        for th in threads:
            th.join()
        assert not errors, errors
        for t, g in enumerate(got):
            if t % 2 == 0:
                assert np.array_equal(bits(g), bits(want_rgb)), f"round {round}, thread {t}: eval"
            else:
                for a, b in zip(g, want_sample):
                    assert np.array_equal(bits(a), bits(b)), f"round {round}, thread {t}: sample"


# Model.project: gp-train's own projection (what `gp-train project` runs) from numpy.

PROJECTION_KEYS = {"input", "latent", "error", "data_space_latent", "data_space_error",
                   "nearest_material", "nearest_error", "neighbours", "outside_valid",
                   "unmeasured"}


def cosine_weights(shape):
    """cos θi · cos θo (0 below the horizon) at each bin's sample angles, (θh, θd, φd): gp-core's
    convention (TableShape::bin_angles, HalfDiffAngles::to_directions; gp-train's
    fit::gram::cosine_weight) redone in numpy. Sample i of θh sits at (i / nθh)² · π/2, of θd
    at i / nθd · π/2, of φd at i / nφd · π, with φh = 0; in the half-vector frame ωi is
    d = (sin θd cos φd, sin θd sin φd, cos θd) and ωo is d reflected about the half vector,
    (−dx, −dy, dz), both rotated by θh about y: z = ∓dx sin θh + dz cos θh."""
    n_th, n_td, n_pd = shape
    th = (np.arange(n_th) / n_th) ** 2 * (np.pi / 2)
    td = np.arange(n_td) / n_td * (np.pi / 2)
    pd = np.arange(n_pd) / n_pd * np.pi
    th, td, pd = np.meshgrid(th, td, pd, indexing="ij")
    dx, dz = np.sin(td) * np.cos(pd), np.cos(td)
    z_i = -dx * np.sin(th) + dz * np.cos(th)
    z_o = dx * np.sin(th) + dz * np.cos(th)
    return np.maximum(z_i * z_o, 0.0)


def physical_error(model, latent, table):
    """`error` recomputed here: the material at `latent` baked with the default options
    (negatives clamped, −1 where the model has no data) against `table`, cosine-weighted
    relative RMSE over the bins the model has data for and the table measured in all 3
    channels."""
    baked = model.material(latent=latent).bake().astype(np.float64)
    both = (baked >= 0).all(axis=0) & (table >= 0).all(axis=0)
    w = cosine_weights(model.table_shape)[both]
    residual = (w * ((baked[:, both] - table[:, both]) ** 2).sum(axis=0)).sum()
    norm = (w * (table[:, both] ** 2).sum(axis=0)).sum()
    return np.sqrt(residual / norm)


def no_leftover_folders():
    """Whether every temporary folder this process's projections made is gone."""
    return not list(pathlib.Path(tempfile.gettempdir()).glob(f"gpbrdf-py-project-{os.getpid()}-*"))


def check_projection_dict(p, model):
    assert set(p) == PROJECTION_KEYS
    assert p["input"] == "table"
    for key in ("latent", "data_space_latent"):
        assert isinstance(p[key], np.ndarray) and p[key].dtype == np.float64
        assert p[key].shape == (model.latent_dim,)
    assert len(p["neighbours"]) == 3
    assert all(set(n) == {"name", "index", "distance"} for n in p["neighbours"])
    distances = [n["distance"] for n in p["neighbours"]]
    assert distances == sorted(distances)
    for n in p["neighbours"]:
        assert model.names[n["index"]] == n["name"]
        assert n["distance"] == pytest.approx(np.linalg.norm(model.latent[n["index"]] - p["latent"]),
                                              rel=1e-12, abs=1e-12)
    assert p["nearest_material"] in model.names


@pytest.mark.parametrize("which", [1, 2])  # the default model, its linear-space twin
def test_project_a_training_table_gives_its_latent_point(database, which):
    db, model = database[0], gpbrdf.Model(database[which])
    for i, name in enumerate(model.names):
        p = model.project(gpbrdf.read_merl(db / f"{name}.binary"))
        check_projection_dict(p, model)
        # The Gram search finds the material's own point, and a refinement that only trades
        # f32 storage rounding is not kept.
        for key in ("data_space_latent", "latent"):
            off = np.abs(p[key] - model.latent[i]).max()
            assert off <= 1e-4, (name, key, p[key], model.latent[i])
        assert p["error"] <= 1e-6, (name, p["error"])
        assert p["nearest_material"] == name
        assert p["nearest_error"] <= 1e-6
        assert p["neighbours"][0]["name"] == name
        assert p["unmeasured"] == 0.0
    assert no_leftover_folders()


def outsider(db, model):
    """Off the manifold: a training table scaled by 1.3, a tenth of its bins unmeasured and one
    bin with one channel unmeasured (left out as a whole)."""
    a = gpbrdf.read_merl(db / f"{model.names[0]}.binary")
    table = np.where(a >= 0, 1.3 * a, -1.0)
    hole = np.random.default_rng(5).random(table.shape[1:]) < 0.1
    table[:, hole] = -1.0
    table[1, 2, 3, 4] = -1.0
    return table


@pytest.mark.parametrize("which", [1, 2])
def test_project_error_is_the_physical_rmse_recomputed_in_numpy(database, which):
    db, model = database[0], gpbrdf.Model(database[which])
    table = outsider(db, model)
    p = model.project(table)
    check_projection_dict(p, model)
    assert 0.01 < p["error"] < 0.5
    assert p["error"] == pytest.approx(physical_error(model, p["latent"], table), rel=1e-6, abs=0.0)
    assert p["unmeasured"] > 0.05
    # The nearest material's error is its own table's against the input (the model stores the
    # training file, to f32 rounding), over the same bins.
    own = gpbrdf.read_merl(db / f"{p['nearest_material']}.binary")
    valid = (model.material(name=p["nearest_material"]).bake() >= 0).all(axis=0)
    both = valid & (table >= 0).all(axis=0)
    w = cosine_weights(model.table_shape)[both]
    nearest_error = np.sqrt((w * ((own[:, both] - table[:, both]) ** 2).sum(axis=0)).sum()
                            / (w * (table[:, both] ** 2).sum(axis=0)).sum())
    assert p["nearest_error"] == pytest.approx(nearest_error, rel=1e-5)
    # Any float type and memory layout gives the same answer.
    again = model.project(np.asfortranarray(table.astype(np.float32).astype(np.float64)))
    assert np.array_equal(again["latent"], model.project(table.astype(np.float32))["latent"])
    assert no_leftover_folders()


def test_project_equals_the_command_line(database, tmp_path):
    """The same Rust code as `gp-train project`: the same numbers as its JSON."""
    import json

    from conftest import gp_train

    db, model_path, _ = database
    model = gpbrdf.Model(model_path)
    table = outsider(db, model)
    path = tmp_path / "outsider.binary"
    gpbrdf.write_merl(path, table)
    out = tmp_path / "out.json"
    gp_train("project", model_path, path, "--json", out, "--evals", "150")
    [cli] = json.loads(out.read_text())
    p = model.project(table, evals=150)
    assert set(cli) == PROJECTION_KEYS
    for key in PROJECTION_KEYS - {"input", "neighbours"}:
        got = p[key].tolist() if isinstance(p[key], np.ndarray) else p[key]
        assert got == cli[key], key
    assert p["neighbours"] == cli["neighbours"]


def test_project_bad_input_raises(database, tmp_path):
    import shutil

    db, model_path, linear_path = database
    model = gpbrdf.Model(model_path)
    table = gpbrdf.read_merl(db / f"{model.names[0]}.binary")
    with pytest.raises(ValueError, match=r"shape \(3, 8, 16, 32\) but the model's tables are \(3, 16, 16, 32\)"):
        model.project(table[:, ::2])
    with pytest.raises(ValueError, match=r"\(3, theta_h, theta_d, phi_d\)"):
        model.project(table[0])
    with pytest.raises(ValueError, match=r"\(3, theta_h, theta_d, phi_d\)"):
        model.project(np.concatenate([table, table[:1]]))
    nan = table.copy()
    nan[2, 5, 6, 7] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        model.project(nan)
    inf = table.copy()
    inf[0, 0, 0, 0] = np.inf
    with pytest.raises(ValueError, match="infinite"):
        model.project(inf)
    with pytest.raises(OverflowError):
        model.project(table, evals=-1)
    # The file replaced (atomically, as gp-train writes) under an open Model.
    copy = tmp_path / "m.gpb"
    shutil.copy(model_path, copy)
    opened = gpbrdf.Model(copy)
    shutil.copy(linear_path, tmp_path / "other.gpb")
    (tmp_path / "other.gpb").replace(copy)
    with pytest.raises(ValueError, match="replaced"):
        opened.project(table)
    assert no_leftover_folders()
    closed = gpbrdf.Model(model_path)
    closed.close()
    with pytest.raises(ValueError, match="closed"):
        closed.project(table)


def test_project_releases_the_gil(database):
    """Threads projecting at once each get what one projection alone gets."""
    import threading

    db, model_path, _ = database
    model = gpbrdf.Model(model_path)
    table = outsider(db, model)
    want = model.project(table, evals=100)
    got, errors = [None] * 3, []

    def run(t):
        try:
            got[t] = model.project(table, evals=100)
        except Exception as e:  # noqa: BLE001 - reported below
            errors.append((t, e))

    threads = [threading.Thread(target=run, args=(t,)) for t in range(3)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    assert not errors, errors
    for g in got:
        assert np.array_equal(g["latent"], want["latent"]) and g["error"] == want["error"]
    assert no_leftover_folders()
