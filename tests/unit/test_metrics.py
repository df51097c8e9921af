"""KNN-MSE, GTC and NIEQA against plain references and known invariances."""

import numpy as np
import pytest

from psrcore.metrics import asim, gtc, knn_mse, nieqa


def _rotation(dim, seed):
    Q, R = np.linalg.qr(np.random.default_rng(seed).normal(size=(dim, dim)))
    return Q * np.sign(np.diag(R))


def _knn_mse_brute_force(states, truth, k, queries):
    total = 0.0
    for q in queries:
        distances = np.linalg.norm(states - states[q], axis=1)
        distances[q] = np.inf
        neighbours = np.argsort(distances)[:k]
        total += np.mean([np.sum((truth[q] - truth[n]) ** 2) for n in neighbours])
    return total / len(queries)


@pytest.mark.parametrize("k", [1, 5])
def test_knn_mse_matches_brute_force(k):
    rng = np.random.default_rng(0)
    states, truth = rng.normal(size=(200, 3)), rng.normal(size=(200, 2))
    expected = _knn_mse_brute_force(states, truth, k, range(200))
    assert knn_mse(states, truth, k=k) == pytest.approx(expected, rel=1e-12)


def test_knn_mse_query_subset_matches_brute_force():
    rng = np.random.default_rng(1)
    states, truth = rng.normal(size=(300, 2)), rng.normal(size=(300, 3))
    queries = np.sort(np.random.default_rng(7).choice(300, 50, replace=False))
    expected = _knn_mse_brute_force(states, truth, 5, queries)
    assert knn_mse(states, truth, n_queries=50, random_state=7) == pytest.approx(expected)
    assert knn_mse(states, truth, n_queries=50, random_state=7) == knn_mse(
        states, truth, n_queries=50, random_state=7
    )


def test_knn_mse_ground_truth_is_the_floor():
    rng = np.random.default_rng(2)
    truth = rng.uniform(size=(400, 2))
    floor = knn_mse(truth, truth)
    # the k nearest in ground truth minimise the sum of squared ground-truth distances
    for embedding in [rng.normal(size=(400, 2)), truth + rng.normal(0, 0.05, (400, 2))]:
        assert floor <= knn_mse(embedding, truth)
    assert knn_mse(truth + rng.normal(0, 0.05, (400, 2)), truth) < knn_mse(
        rng.normal(size=(400, 2)), truth
    )
    # every point with k exact twins: the floor is 0
    clustered = np.repeat(rng.normal(size=(20, 2)), 6, axis=0)
    assert knn_mse(clustered, clustered, k=5) == 0.0


def test_knn_mse_invariant_to_rotation_scaling_translation():
    rng = np.random.default_rng(3)
    states, truth = rng.normal(size=(300, 4)), rng.normal(size=(300, 2))
    moved = 7.5 * states @ _rotation(4, 0).T + 3.0
    assert knn_mse(moved, truth) == pytest.approx(knn_mse(states, truth), rel=1e-12)


def test_knn_mse_excludes_the_query_not_its_twin():
    states = np.array([[0.0], [0.0], [10.0], [14.0]])
    truth = np.array([[0.0], [1.0], [5.0], [9.0]])
    # the twins 0 and 1 are each other's neighbour, 2 and 3 too: (1 + 1 + 16 + 16) / 4
    assert knn_mse(states, truth, k=1) == pytest.approx((1 + 1 + 16 + 16) / 4)


def test_knn_mse_errors():
    states = np.zeros((10, 2))
    with pytest.raises(ValueError, match=r"k=10 must be in \[1, 9\]"):
        knn_mse(states, states, k=10)
    with pytest.raises(ValueError, match="ground_truth has 9 rows, expected n_samples=10"):
        knn_mse(states, states[:9])
    with pytest.raises(ValueError, match=r"n_queries=0 must be in \[1, 10\]"):
        knn_mse(states, states, n_queries=0)
    with pytest.raises(ValueError, match="states must be finite"):
        knn_mse(np.full((10, 2), np.nan), states)


def test_gtc_permutation_and_scaling_is_one():
    rng = np.random.default_rng(4)
    truth = rng.normal(size=(500, 3))
    states = np.c_[truth[:, [2, 0, 1]] * [2.0, -0.5, 10.0] + 4.0, rng.normal(size=500)]
    score = gtc(states, truth)
    np.testing.assert_allclose(score.per_dimension, 1.0)
    assert score.mean == pytest.approx(1.0)


def test_gtc_matches_corrcoef_and_noise_is_near_zero():
    rng = np.random.default_rng(5)
    truth, states = rng.normal(size=(5000, 2)), rng.normal(size=(5000, 3))
    per_dimension, mean = gtc(states, truth)
    expected = [
        max(abs(np.corrcoef(truth[:, i], states[:, j])[0, 1]) for j in range(3)) for i in [0, 1]
    ]
    np.testing.assert_allclose(per_dimension, expected, atol=1e-12)
    assert mean < 0.1


def test_gtc_does_not_match_ground_truth_with_itself():
    # srl-zoo's max over the stacked matrix would give ~1 for correlated ground-truth dimensions
    rng = np.random.default_rng(6)
    first = rng.normal(size=2000)
    truth = np.c_[first, first + 0.01 * rng.normal(size=2000)]
    assert gtc(rng.normal(size=(2000, 2)), truth).mean < 0.1


def test_gtc_constant_columns_give_zero_not_nan():
    truth = np.c_[np.arange(10.0), np.ones(10)]
    per_dimension, _ = gtc(np.c_[np.arange(10.0), np.full(10, 3.0)], truth)
    np.testing.assert_allclose(per_dimension, [1.0, 0.0])


def _asim_brute_force_2d(X, Y, n_angles=3600):
    """min over rotations/reflections on a fine grid; scales by plain least squares."""
    X, Y = X - X.mean(axis=0), Y - Y.mean(axis=0)
    best = np.inf
    for theta in np.linspace(0, 2 * np.pi, n_angles, endpoint=False):
        rotation = np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])
        for Q in (rotation, rotation @ np.diag([1.0, -1.0])):
            # X ~ sum_j lambda_j y_j q_j^T: columns of the design are vec(y_j q_j^T)
            design = np.stack([np.outer(Y[:, j], Q[:, j]).ravel() for j in range(2)], axis=1)
            scales = np.linalg.lstsq(design, X.ravel(), rcond=None)[0]
            best = min(best, np.sum((X.ravel() - design @ scales) ** 2))
    return best / np.sum(X**2)


@pytest.mark.parametrize("seed", range(3))
def test_asim_matches_brute_force_in_2d(seed):
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(12, 2))
    Y = X @ rng.normal(size=(2, 2)) + 0.5 * rng.normal(size=(12, 2))
    assert float(asim(X, Y)) == pytest.approx(_asim_brute_force_2d(X, Y), abs=1e-5)


def test_nieqa_rotated_scaled_copy_is_perfect():
    rng = np.random.default_rng(8)
    truth = rng.uniform(size=(300, 3))
    for states in [
        2.5 * truth @ _rotation(3, 1).T - 1.0,  # rigid motion and uniform scaling
        truth @ _rotation(3, 2).T * [5.0, 0.1, 1.0],  # normalised axes: anisotropic scaling
        np.c_[truth @ _rotation(3, 3).T, np.zeros(300)],  # an extra, unused learned dimension
    ]:
        score = nieqa(states, truth, n_neighbors=8)
        assert max(score) < 1e-8


def test_nieqa_random_embedding_scores_worse():
    rng = np.random.default_rng(9)
    truth = rng.uniform(size=(300, 2))
    noisy = truth + rng.normal(0, 0.02, (300, 2))
    good = nieqa(noisy, truth, n_neighbors=10)
    bad = nieqa(rng.normal(size=(300, 2)), truth, n_neighbors=10)
    assert bad.local_measure > 0.3 and bad.global_measure > 0.9
    assert good.local_measure < bad.local_measure and good.global_measure < bad.global_measure
    assert all(0.0 <= value <= 1.0 for value in (*good, *bad))
    assert bad.overall == pytest.approx(0.5 * (bad.local_measure + bad.global_measure))


def test_nieqa_landmarks_and_errors():
    rng = np.random.default_rng(10)
    truth = rng.uniform(size=(100, 2))
    states = rng.normal(size=(100, 2))
    first = nieqa(states, truth, n_landmarks=30, random_state=1)
    assert first == nieqa(states, truth, n_landmarks=30, random_state=1)
    assert nieqa(states, truth, alpha=1.0).overall == pytest.approx(first.local_measure)
    with pytest.raises(ValueError, match=r"alpha=1.5 must be in \[0.0, 1.0\]"):
        nieqa(states, truth, alpha=1.5)
    with pytest.raises(ValueError, match=r"n_neighbors=100 must be in \[1, 99\]"):
        nieqa(states, truth, n_neighbors=100)
    with pytest.raises(TypeError, match="n_landmarks=2.5 must be an integer or None"):
        nieqa(states, truth, n_landmarks=2.5)


def test_nieqa_leaves_out_neighbourhoods_without_spread():
    rng = np.random.default_rng(11)
    truth = np.r_[np.zeros((30, 1)), rng.uniform(size=(70, 1))]  # 30 copies of one point
    states = rng.normal(size=(100, 2))
    spread_only = nieqa(states[30:], truth[30:], n_neighbors=5).local_measure
    assert nieqa(states, truth, n_neighbors=5).local_measure >= 0.9 * spread_only
    assert nieqa(np.zeros((10, 2)), np.zeros((10, 1)), n_neighbors=3) == (0.0, 0.0, 0.0)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_nieqa_ranks_states_of_more_dimensions_than_the_ground_truth(seed):
    """The in-hand case: a 1-D angle, 600 samples, k = 10 (issue 17)."""
    rng = np.random.default_rng(seed)
    angle = rng.uniform(-90, 90, (600, 1))
    states = {
        "padded": np.hstack([angle, rng.normal(0, angle.std(), (600, 4))]),  # the truth in it
        "noisy": angle + rng.normal(0, 5, (600, 1)),  # the truth with 5 deg of noise
        "random": rng.normal(size=(600, 5)),  # nothing of the truth
    }
    scores = {name: nieqa(s, angle, n_neighbors=10) for name, s in states.items()}
    for measure in ("local_measure", "global_measure", "overall"):
        values = [getattr(scores[name], measure) for name in ("padded", "noisy", "random")]
        assert values == sorted(values) and len(set(values)) == 3, (measure, values)
    assert scores["padded"].overall < 1e-6  # the exact angle is read out of the state
    assert scores["random"].local_measure > 0.8  # chance, not the 0.49 of per-neighbourhood fits
