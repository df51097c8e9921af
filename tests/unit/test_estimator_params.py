"""Every estimator's hyperparameters: bad values named; random_state None, int or Generator."""

import numpy as np
import pytest
from linear_gaussian import LinearGaussianSystem
from pomdp import RandomPOMDP

from psrcore.baselines import KernelRegression, NearestNeighbor
from psrcore.data import Trajectory
from psrcore.features import IndicatorFeatures, RBFFeatures, StringKernelFeatures, Symbolizer
from psrcore.hsepsr import HSEPSR
from psrcore.metrics import knn_mse, nieqa
from psrcore.ngram import MarkovPredictor
from psrcore.srl import AutoEncoder, RoboticPriors
from psrcore.tpsr import TPSR
from psrcore.utils.random import check_random_state

_X = np.random.default_rng(0).normal(size=(60, 4))


def _pomdp():
    return RandomPOMDP(seed=0).sample(600, np.random.default_rng(1))


def _gaussian():
    return LinearGaussianSystem(angle=0.3, noise=0.2, process=0.2).sample(
        120, np.random.default_rng(0)
    )


def _continuous(n_steps):
    return np.random.default_rng(2).normal(size=(n_steps, 2))


def _strings():
    return np.random.default_rng(0).integers(0, 3, size=(12, 4))


# (estimator, data for fit, what its fitted result is compared by)
ESTIMATORS = {
    "tpsr": (
        lambda **kw: TPSR(
            rank=2,
            window=2,
            n_centers=8,
            features="string",
            n_symbols=3,
            subsequence_length=2,
            **kw,
        ),  # fmt: skip
        lambda: [Trajectory(_pomdp().actions[:150], _continuous(150))],
        lambda m: m.b_star_,
    ),
    "tpsr_rbf": (
        lambda **kw: TPSR(rank=3, window=2, n_centers=20, features="rbf", obs_kernel="delta", **kw),
        lambda: [_pomdp()],
        lambda m: m.b_star_,
    ),
    "hsepsr": (
        lambda **kw: HSEPSR(rank=20, **kw),
        lambda: [_gaussian()],
        lambda m: m.initial_state_,
    ),
    "kernel_regression": (KernelRegression, lambda: [_gaussian()], lambda m: m.bandwidth_),
    "nn": (NearestNeighbor, lambda: [_pomdp()], lambda m: m.y_train_),
    "ngram": (MarkovPredictor, lambda: [_pomdp()], lambda m: m.context_counts_[-1]),
    "autoencoder": (
        lambda **kw: AutoEncoder(max_iter=20, **kw),
        lambda: [_X],
        lambda m: m.coefs_[0],
    ),
    "robotic_priors": (
        lambda **kw: RoboticPriors(max_iter=20, n_pairs=200, **kw),
        lambda: [_X],
        lambda m: m.components_,
    ),
    "symbolizer": (lambda **kw: Symbolizer(n_symbols=3, **kw), lambda: [_X], lambda m: m.labels_),
    "rbf_features": (RBFFeatures, lambda: [_X], lambda m: m.bandwidth_),
    "string_features": (StringKernelFeatures, lambda: [_strings()], lambda m: m.n_features_in_),
    "indicator_features": (IndicatorFeatures, lambda: [_strings()], lambda m: m.centers_),
}
PARAMETERS = [
    (name, parameter)
    for name, (make, _, _) in ESTIMATORS.items()
    for parameter in make().get_params()
]


@pytest.mark.parametrize(("name", "parameter"), PARAMETERS, ids=lambda v: str(v))
def test_a_bad_value_of_any_hyperparameter_is_named(name, parameter):
    make, data, _ = ESTIMATORS[name]
    estimator = make().set_params(**{parameter: "x"})
    with pytest.raises((TypeError, ValueError), match=rf"{parameter}='x'"):
        estimator.fit(*data())


RANDOM = [
    name for name, (make, _, _) in ESTIMATORS.items() if "random_state" in make().get_params()
]


@pytest.mark.parametrize("name", RANDOM)
def test_random_state_takes_none_an_int_or_a_generator(name):
    make, data, result = ESTIMATORS[name]
    by_int = [result(make(random_state=3).fit(*data())) for _ in range(2)]
    np.testing.assert_array_equal(by_int[0], by_int[1])
    by_generator = [
        result(make(random_state=np.random.default_rng(3)).fit(*data())) for _ in range(2)
    ]
    np.testing.assert_array_equal(by_generator[0], by_generator[1])
    assert np.all(np.isfinite(result(make(random_state=None).fit(*data()))))
    for bad, error in ((1.5, TypeError), (-1, ValueError), (np.random.RandomState(0), TypeError)):
        with pytest.raises(error, match="random_state="):
            make(random_state=bad).fit(*data())


def test_metrics_take_the_same_random_states():
    states, truth = _X[:, :2], _X[:, 2:]
    for random_state in (None, 0, np.random.default_rng(0)):
        assert knn_mse(states, truth, n_queries=10, random_state=random_state) >= 0
        assert 0 <= nieqa(states, truth, n_landmarks=10, random_state=random_state).overall <= 1
    with pytest.raises(TypeError, match="random_state='x' must be None, an int >= 0 or"):
        knn_mse(states, truth, n_queries=10, random_state="x")


def test_an_int_seed_gives_the_stream_of_make_rng_and_a_generator_is_used_as_is():
    from psrcore.utils import make_rng

    assert check_random_state(7, 1).random() == make_rng(7, 1).random()
    assert check_random_state(7).random() == np.random.default_rng(7).random()
    generator = np.random.default_rng(0)
    assert check_random_state(generator) is generator
    assert check_random_state(generator, 1) is not generator  # a spawned child
