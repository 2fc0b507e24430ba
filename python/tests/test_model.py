"""Model: parameters, validation, energy and forces, index maps."""

from __future__ import annotations

import copy
import pickle

import numpy as np
import pytest

import polytube
from polytube import Model, PolytubeError


def test_defaults_are_the_core_defaults():
    m = Model()
    assert m.to_dict() == {
        "P": 13,
        "N": 20,
        "diagonals": "crossed",
        "mu_s": 4.0e4,
        "mu_s4": 1000.0,
        "mu_b1": 0.0,
        "mu_b3": 1500.0,
        "mu_b4": 500.0,
        "A": 3350.0,
        "B": 2960.0,
        "C": 290.0,
        "mu_c": 50.0,
    }
    assert m.mu_l == 0.0 and Model(mu_l=2.0).to_dict()["mu_l"] == 2.0
    assert (m.P, m.N, m.diagonals, m.mu_c, m.A) == (13, 20, "crossed", 50.0, 3350.0)
    assert m.n_vertices == 41 * 13
    assert (m.n_rings, m.n_hinges, m.n_meshes) == (41, 260, 2)
    assert m.radius == pytest.approx(1 / (2 * np.sin(np.pi / 13)))
    assert Model(**m.to_dict()) == m
    assert m.replace(mu_c=400.0).mu_c == 400.0
    assert m.replace(mu_c=400.0) != m
    assert pickle.loads(pickle.dumps(m)) == m
    assert copy.deepcopy(m) == m
    assert "mu_c=50.0" in repr(m)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"P": 4}, "`model.P` = 4: expected an integer from 5 to 1000"),
        ({"P": -3}, "`model.P` = -3: expected an integer from 5 to 1000"),
        ({"N": 0}, "`model.N` = 0: expected an integer from 1 to 100000"),
        ({"mu_b3": -1.0}, "`model.mu_b3` = -1: expected a finite number ≥ 0"),
        ({"A": float("nan")}, "`model.A` = NaN: expected a finite number ≥ 0"),
        ({"B": float("inf")}, "`model.B` = inf: expected a finite number"),
        ({"diagonals": "diagonal"}, '`model.diagonals` = "diagonal": expected one of'),
        ({"mu_l": -2.0}, "`model.mu_l` = -2: expected a finite number ≥ 0"),
    ],
)
def test_bad_parameters_raise_the_core_message(kwargs, message):
    with pytest.raises(PolytubeError) as err:
        Model(**kwargs)
    assert str(err.value).startswith(message)
    assert "\n" not in str(err.value)
    assert isinstance(err.value, ValueError)


def test_unknown_keywords_and_types_are_rejected():
    with pytest.raises(TypeError):
        Model(mu_q=1.0)
    with pytest.raises(TypeError):
        Model(P="thirteen")


def test_presets():
    assert Model.preset_names()[0] == "wobble"
    assert Model.preset("wobble") == Model()
    ring = Model.preset("ring")
    assert (ring.N, ring.mu_c) == (1, 0.0)
    assert Model.preset("coop-helix-200").mu_b1 == 200.0
    with pytest.raises(PolytubeError, match="unknown preset `wibble`; known presets: wobble"):
        Model.preset("wibble")


def test_reference_is_a_ground_state_of_stretching():
    m = Model(P=7, N=3)
    x = m.reference_positions()
    assert x.shape == (m.n_vertices, 3)
    assert x.dtype == np.float64
    e = m.energy(x)
    assert list(e) == list(polytube.ENERGY_KEYS)
    assert e["total"] == pytest.approx(sum(e[k] for k in polytube.ENERGY_KEYS[:-1]))
    assert abs(e["total"]) < 1e-15
    np.testing.assert_allclose(m.forces(x), 0.0, atol=1e-9)
    np.testing.assert_allclose(m.hinge_sines(x), 0.0, atol=1e-12)


@pytest.mark.parametrize("diagonals", ["crossed", "zigzag", "uniform"])
def test_forces_are_minus_the_gradient(diagonals):
    m = Model(P=5, N=2, diagonals=diagonals, mu_b1=300.0)
    rng = np.random.default_rng(7)
    x = m.reference_positions() + rng.normal(scale=0.05, size=(m.n_vertices, 3))
    f = m.forces(x)
    h = 1e-6
    grad = np.zeros_like(x)
    for i in range(m.n_vertices):
        for c in range(3):
            xp, xm = x.copy(), x.copy()
            xp[i, c] += h
            xm[i, c] -= h
            grad[i, c] = (m.energy(xp)["total"] - m.energy(xm)["total"]) / (2 * h)
    scale = np.abs(f).max()
    np.testing.assert_allclose(f, -grad, rtol=0, atol=1e-6 * scale)


def test_index_maps():
    m = Model(P=6, N=3)
    p = m.P
    assert m.vertex(2, 5) == 2 * p + 5
    assert list(m.ring(3)) == list(range(3 * p, 4 * p))
    assert list(m.protofilament(1)) == [k * p + 1 for k in range(m.n_rings)]
    assert m.hinge_vertices(1, 5) == (3 * p + 5, 3 * p)
    hinges = m.hinges()
    assert hinges.shape == (m.n_hinges, 2)
    assert tuple(hinges[1 * p + 5]) == m.hinge_vertices(1, 5)
    assert np.array_equal(m.edges("b2"), hinges)
    assert m.edges("b1").shape == ((m.N + 1) * p, 2)
    assert m.edges("b3").shape == (2 * m.N * p, 2)
    assert m.edges("B4").shape == (4 * m.N * p, 2)
    assert m.triangles().shape == (4 * m.N * p, 3)
    assert m.triangles(1).shape == (4 * m.N * p, 3)
    for bad in [lambda: m.ring(m.n_rings), lambda: m.ring(-1), lambda: m.protofilament(p)]:
        with pytest.raises(PolytubeError, match="expected 0 ≤"):
            bad()
    with pytest.raises(PolytubeError, match="n 3: expected 0 ≤ n < 3"):
        m.hinge_vertices(3, 0)
    with pytest.raises(PolytubeError, match="expected 0 ≤ mesh < 1"):
        Model(P=6, N=3, diagonals="zigzag").triangles(1)
    with pytest.raises(PolytubeError, match="edge kind"):
        m.edges("b5")


def test_hinge_sines_are_the_mean_of_the_meshes():
    m = Model(P=7, N=4)
    rng = np.random.default_rng(3)
    x = m.reference_positions() + rng.normal(scale=0.03, size=(m.n_vertices, 3))
    s = m.hinge_sines(x)
    per = m.hinge_sines_per_mesh(x)
    assert s.shape == (m.N, m.P)
    assert per.shape == (2, m.N, m.P)
    np.testing.assert_allclose(s, per.mean(axis=0), rtol=0, atol=1e-15)
    # Bending one hinge ring's vertices inward bends those hinges (s changes sign with
    # the fold's direction): a ring pulled in gives s of one sign on every hinge.
    y = m.reference_positions()
    ring = m.ring(3)  # hinge ring of section n = 1
    y[ring, :2] *= 0.97
    s = m.hinge_sines(y)
    assert np.all(np.sign(s[1]) == np.sign(s[1, 0])) and abs(s[1, 0]) > 1e-3
    np.testing.assert_allclose(s[3], 0.0, atol=1e-12)
    v = m.vertex_hinge_sines(y)
    assert v.shape == (m.n_vertices,)


def test_bad_arrays_name_expected_and_got():
    m = Model(P=5, N=1)
    with pytest.raises(PolytubeError, match=r"positions: expected shape \(15, 3\), got \(14, 3\)"):
        m.energy(np.zeros((14, 3)))
    with pytest.raises(PolytubeError, match=r"expected shape \(15, 3\), got \(45,\)"):
        m.forces(np.zeros(45))
    with pytest.raises(PolytubeError, match=r"got \(15, 3, 1\)"):
        m.hinge_sines(np.zeros((15, 3, 1)))
    with pytest.raises(PolytubeError, match="expected an array of numbers"):
        m.energy("not an array")
    with pytest.raises(PolytubeError, match="expected an array of numbers"):
        m.energy([[1, 2], [3]])
    # Lists, other dtypes and non-contiguous arrays are converted.
    x = m.reference_positions()
    e = m.energy(x)
    assert m.energy(x.tolist()) == e
    assert m.energy(np.asfortranarray(x)) == e
    assert m.energy(np.hstack([x, x])[:, :3]) == e
    # Non-finite, boolean and complex positions are refused, naming the place.
    y = x.copy()
    y[3, 0] = np.nan
    with pytest.raises(PolytubeError, match=r"positions: \[3, 0\] = NaN: expected finite"):
        m.energy(y)
    with pytest.raises(PolytubeError, match="booleans"):
        m.energy(np.ones((15, 3), dtype=bool))
    with pytest.raises(PolytubeError, match="complex"):
        m.forces(x + 0j)


def test_the_lateral_coupling_is_its_own_term():
    m = Model(N=3, mu_l=40.0)
    assert m.mu_l == 40.0 and m.replace(mu_l=0.0).mu_l == 0.0
    rng = np.random.default_rng(4)
    x = m.reference_positions() + 0.05 * rng.standard_normal((m.n_vertices, 3))
    e = m.energy(x)
    assert e["lateral"] > 0.0
    assert Model(N=3).energy(x)["lateral"] == 0.0
    assert e["total"] == pytest.approx(Model(N=3).energy(x)["total"] + e["lateral"])


def test_an_unknown_keyword_is_a_type_error():
    with pytest.raises(TypeError, match="unexpected keyword argument 'mu_x'"):
        Model(mu_x=1.0)


def test_the_start_number_is_a_model_parameter():
    m = Model(start=3)
    assert m.start == 3 and Model().start == 0
    assert m.to_dict()["start"] == 3 and "start" not in Model().to_dict()
    assert Model(**m.to_dict()) == m
    assert m.replace(start=0) == Model() and Model().replace(start=3) == m
    assert pickle.loads(pickle.dumps(m)) == m
    assert "start=3" in repr(m)
    assert Model.preset("microtubule-13-3").start == 3
    assert Model.preset("microtubule-14-3").to_dict()["start"] == 3
    assert Model.preset("microtubule-14-3").P == 14
    assert polytube.Config({"model": {"start": 3}}).model == m
    assert polytube.Config({"model": {"start": 3}}).to_dict()["model"]["start"] == 3
    assert "start" not in polytube.Config().to_dict()["model"]


def test_the_reprs_show_the_start_number_when_it_is_not_0():
    # As a configuration file: `start` after the sizes on an S-start lattice, absent at 0.
    helical = Model(P=13, N=4, start=3)
    symmetric = Model(P=13, N=4)
    config = polytube.Config({"model": {"N": 4, "start": 3}})
    objects = [
        (helical, symmetric),
        (config, polytube.Config({"model": {"N": 4}})),
        (polytube.Simulation(helical), polytube.Simulation(symmetric)),
        (polytube.Ensemble(helical, 2), polytube.Ensemble(symmetric, 2)),
    ]
    for with_start, without in objects:
        assert "P=13, N=4, start=3" in repr(with_start), repr(with_start)
        assert "P=13, N=4" in repr(without) and "start" not in repr(without), repr(without)
    assert repr(config).startswith("Config(P=13, N=4, start=3, T=")
    assert repr(polytube.Simulation(helical)).startswith("Simulation(P=13, N=4, start=3, T=")


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"start": 13}, "`model.start` = 13: expected an integer from 0 to 12 (0 ≤ S < P = 13"),
        ({"start": 5, "N": 2}, "`model.start` = 5: expected an integer from 0 to 4"),
        ({"start": -1}, "`model.start` = -1: expected an integer from 0 to P−1 and at most 2N"),
        ({"start": True}, "`model.start` = True: expected an integer from 0 to P−1"),
    ],
)
def test_a_bad_start_number_names_the_argument_and_its_range(kwargs, message):
    with pytest.raises(PolytubeError) as err:
        Model(**kwargs)
    assert str(err.value).startswith(message)
    assert "\n" not in str(err.value)
    with pytest.raises(TypeError):
        Model(start=3.0)


@pytest.mark.parametrize(("p", "s"), [(13, 3), (14, 3), (7, 2)])
def test_index_maps_of_a_start_lattice(p, s):
    m = Model(P=p, N=3, start=s)
    rings = 2 * m.N + 1
    assert m.n_vertices == rings * p + s
    assert m.reference_positions().shape == (m.n_vertices, 3)
    for k in range(rings):
        assert list(m.ring(k)) == list(range(k * p, (k + 1) * p))
    column0 = list(m.protofilament(0))
    assert len(column0) == rings + s
    assert column0 == [k * p for k in range(rings)] + list(range(rings * p, rings * p + s))
    assert [m.vertex(k, 0) for k in range(rings + s)] == column0
    for j in range(1, p):
        assert list(m.protofilament(j)) == [k * p + j for k in range(rings)]
    with pytest.raises(PolytubeError, match=f"k {rings}: expected 0 ≤ k < {rings}"):
        m.vertex(rings, 1)
    with pytest.raises(PolytubeError, match=f"k {rings + s}: expected 0 ≤ k < {rings + s}"):
        m.vertex(rings + s, 0)
    # Every vertex is in exactly one column, and in a ring unless it is column 0's above 2N.
    cols = np.concatenate([m.protofilament(j) for j in range(p)])
    assert sorted(cols) == list(range(m.n_vertices))
    # The last protofilament's hinge closes onto column 0, S rings higher.
    for n in range(m.N):
        assert m.hinge_vertices(n, 0) == (m.vertex(2 * n + 1, 0), m.vertex(2 * n + 1, 1))
        assert m.hinge_vertices(n, p - 1) == (
            m.vertex(2 * n + 1, p - 1),
            m.vertex(2 * n + 1 + s, 0),
        )
    assert tuple(m.hinges()[2 * p - 1]) == m.hinge_vertices(1, p - 1)
    assert m.edges("b3").shape == (2 * m.N * p + s, 2)
    # The clamped rings are the first vertices, P a ring; the reference rises S/P a column.
    assert m.clamped(2) == 2 * p
    x = m.reference_positions()
    np.testing.assert_allclose(x[m.protofilament(0), 2], np.arange(rings + s), atol=1e-12)
    np.testing.assert_allclose(x[m.ring(0), 2], np.arange(p) * s / p, atol=1e-12)
    e = m.energy(x)
    assert abs(e["total"]) < 1e-9
    np.testing.assert_allclose(m.forces(x), 0.0, atol=1e-6)


def test_forces_of_a_start_lattice_are_minus_the_gradient():
    m = Model(P=7, N=2, start=3, mu_b1=300.0, mu_l=20.0)
    rng = np.random.default_rng(11)
    x = m.reference_positions() + rng.normal(scale=0.05, size=(m.n_vertices, 3))
    f = m.forces(x)
    h = 1e-6
    grad = np.zeros_like(x)
    for i in range(m.n_vertices):
        for c in range(3):
            xp, xm = x.copy(), x.copy()
            xp[i, c] += h
            xm[i, c] -= h
            grad[i, c] = (m.energy(xp)["total"] - m.energy(xm)["total"]) / (2 * h)
    np.testing.assert_allclose(f, -grad, rtol=0, atol=1e-6 * np.abs(f).max())
