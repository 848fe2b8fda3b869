"""The n-component linear-mixture packing (Yu-Standish, de Larrard) of model/packing.py."""

from __future__ import annotations

import numpy as np
import pytest

from susp_cli.model.packing import DEFAULT_PHI_J0, DEFAULT_PHI_JMU, DeLarrard, YuStandish, linear_mixture_phi_j_n

MODELS = [YuStandish(DEFAULT_PHI_J0), YuStandish(DEFAULT_PHI_JMU, constants="1996"), DeLarrard(DEFAULT_PHI_J0)]


@pytest.mark.parametrize("model", MODELS, ids=lambda m: m.describe())
def test_two_classes_are_the_bidisperse_model_to_round_off(model):
    for delta in (1.0, 1.2, 2.0, 4.0, 10.0, 100.0):
        for alpha in np.linspace(0, 1, 41):
            n = model.phi_j_classes([1.0, delta], [alpha, 1 - alpha])
            two = float(model.phi_j(delta, alpha))
            assert n == pytest.approx(two, rel=1e-14, abs=0), (delta, alpha)
            # the order of the classes and the length unit do not matter
            assert model.phi_j_classes([3e-6 * delta, 3e-6], [1 - alpha, alpha]) == pytest.approx(two, rel=1e-13)


@pytest.mark.parametrize("model", MODELS, ids=lambda m: m.describe())
def test_splitting_a_class_changes_nothing(model):
    radius, x = np.array([1.0, 2.5, 7.0]), np.array([0.2, 0.3, 0.5])
    whole = model.phi_j_classes(radius, x)
    split = model.phi_j_classes(np.r_[radius, 2.5], np.r_[0.2, 0.1, 0.5, 0.2])
    assert split == pytest.approx(whole, rel=1e-14)
    assert model.phi_j_classes([2.0, 2.0, 2.0], [0.2, 0.3, 0.5]) == pytest.approx(model.phi_l, rel=1e-14)


@pytest.mark.parametrize("model", MODELS[:1] + MODELS[2:], ids=lambda m: m.describe())
def test_three_widely_separated_sizes_reach_the_furnas_limit(model):
    """r -> 0: each class fills the voids of the larger ones; phi_J = 1 - (1 - p)^3 at
    volumes p, p(1-p), p(1-p)^2 (Furnas)."""
    p = model.phi_l
    x = np.array([p, p * (1 - p), p * (1 - p) ** 2])
    x /= x.sum()
    phi = model.phi_j_classes([1e24, 1e12, 1.0], x)
    assert phi == pytest.approx(1 - (1 - p) ** 3, abs=2e-4)
    # and any other split of the same three sizes packs worse
    rng = np.random.default_rng(1)
    for _ in range(200):
        y = rng.dirichlet(np.ones(3))
        assert model.phi_j_classes([1e24, 1e12, 1.0], y) <= phi + 1e-12


@pytest.mark.parametrize("model", MODELS, ids=lambda m: m.describe())
def test_an_empty_class_changes_nothing(model):
    """An empty class must not dominate: its branch can exceed the others (by up to 0.025 in phi here)."""
    rng = np.random.default_rng(0)
    for _ in range(2000):
        r = np.sort(np.exp(rng.uniform(0, 5, 3)))
        w = rng.uniform()
        two = model.phi_j_classes(r[[0, 2]], [w, 1 - w])
        assert model.phi_j_classes(r, [w, 0.0, 1 - w]) == pytest.approx(two, rel=1e-14), (r, w)


def test_the_function_takes_per_class_pure_values():
    r = [1.0, 4.0]
    f = lambda q: (np.zeros_like(q), np.zeros_like(q))  # noqa: E731 (no interaction: linear mix of V)
    phi = linear_mixture_phi_j_n([0.6, 0.5], r, [0.5, 0.5], f)
    assert phi == pytest.approx(1 / (0.5 / 0.6 + 0.5 / 0.5))
