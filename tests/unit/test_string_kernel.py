"""Gap-weighted subsequence string kernel (Lodhi et al. 2002) against independent truths."""

import itertools

import numpy as np
import pytest
from sklearn.base import clone

from psrcore.features.string_kernel import (
    StringKernelFeatures,
    _gap_weighted_kernel_pair,
    gap_weighted_kernel,
)

WORDS = ["cat", "car", "bat", "bar"]
SYMBOLS = {letter: index for index, letter in enumerate("abcrt")}


def encode(word):
    return [SYMBOLS[letter] for letter in word]


def brute_force_kernel(s, t, decay, p):
    """sum_u phi_u(s) phi_u(t) by enumerating all index tuples; negative symbols are padding."""
    total = 0.0
    for i in itertools.combinations(range(len(s)), p):
        if any(s[k] < 0 for k in i):
            continue
        for j in itertools.combinations(range(len(t)), p):
            if all(s[a] == t[b] for a, b in zip(i, j, strict=True)):
                total += decay ** (i[-1] - i[0] + 1) * decay ** (j[-1] - j[0] + 1)
    return total


def lodhi_truth(decay):
    """Hand-computed K_2 over cat/car/bat/bar: phi(xyz) = (xy: l^2, xz: l^3, yz: l^2)."""
    self_kernel = 2 * decay**4 + decay**6
    shared = {  # the one common length-2 subsequence, each weighted l^2 in both words
        ("cat", "car"): "ca",
        ("cat", "bat"): "at",
        ("car", "bar"): "ar",
        ("bat", "bar"): "ba",
    }
    truth = np.zeros((4, 4))
    for a, b in itertools.product(range(4), repeat=2):
        pair = (WORDS[a], WORDS[b])
        if a == b:
            truth[a, b] = self_kernel
        elif pair in shared or pair[::-1] in shared:
            truth[a, b] = decay**4
    return truth


@pytest.mark.parametrize("decay", [0.5, 0.8, 1.0])
def test_lodhi_example(decay):
    words = np.array([encode(word) for word in WORDS])
    truth = lodhi_truth(decay)
    np.testing.assert_allclose(gap_weighted_kernel(words, words, decay, 2), truth, rtol=1e-12)
    pairwise = [[_gap_weighted_kernel_pair(s, t, decay, 2) for t in words] for s in words]
    np.testing.assert_allclose(pairwise, truth, rtol=1e-12)
    assert truth[0, 3] == 0 and truth[1, 2] == 0  # cat-bar and car-bat share nothing
    features = StringKernelFeatures(decay=decay, subsequence_length=2).fit(words)
    normalised = features.transform(words)
    expected = np.where(truth > 0, 1 / (2 + decay**2), 0.0)
    np.fill_diagonal(expected, 1.0)
    np.testing.assert_allclose(normalised, expected, rtol=1e-12)


def test_lodhi_feature_vector_of_cat():
    decay = 0.7
    cat = encode("cat")
    for pair, weight in [("ca", decay**2), ("ct", decay**3), ("at", decay**2)]:
        # phi_u(cat) = K_2(cat, u) / phi_u(u) with phi_u(u) = l^2 for a two-letter u
        assert _gap_weighted_kernel_pair(cat, encode(pair), decay, 2) == pytest.approx(
            weight * decay**2
        )


def random_padded_strings(rng, n, width, alphabet, padding):
    lengths = rng.integers(0, width + 1, size=n)
    strings = rng.integers(0, alphabet, size=(n, width))
    strings[np.arange(width)[None, :] >= lengths[:, None]] = padding
    return strings


@pytest.mark.parametrize("p", [1, 2, 3, 4])
@pytest.mark.parametrize("decay", [0.3, 0.75, 1.0])
def test_dp_and_matrix_match_brute_force(p, decay):
    rng = np.random.default_rng(10 * p + int(100 * decay))
    S = random_padded_strings(rng, 6, 6, 3, padding=-1)
    T = random_padded_strings(rng, 5, 7, 3, padding=-7)
    S[0, :] = -1  # empty string
    S[1, : p - 1], S[1, p - 1 :] = 0, -1  # shorter than p, all equal symbols
    S[-1] = rng.integers(0, 3, size=6)  # full length, and a subsequence of T's last row
    T[-1, [0, 2, 3, 4, 5, 6]], T[-1, 1] = S[-1], 2
    truth = np.array([[brute_force_kernel(s, t, decay, p) for t in T] for s in S])
    assert truth.any()
    pairwise = [[_gap_weighted_kernel_pair(s, t, decay, p) for t in T] for s in S]
    np.testing.assert_allclose(pairwise, truth, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(gap_weighted_kernel(S, T, decay, p), truth, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(
        gap_weighted_kernel(S, S, decay, p).diagonal(),
        [brute_force_kernel(s, s, decay, p) for s in S],
        rtol=1e-12,
        atol=1e-15,
    )


def test_padding_matches_padding_nowhere():
    S = np.array([[0, 1, -1, -1]])
    T = np.array([[0, 1, -1, -1]])
    assert gap_weighted_kernel(S, T, 1.0, 3)[0, 0] == 0.0
    assert gap_weighted_kernel(S, T, 1.0, 2)[0, 0] == pytest.approx(1.0)


def test_matrix_in_chunks_equals_unchunked(monkeypatch):
    import psrcore.features.string_kernel as module

    rng = np.random.default_rng(3)
    S, T = rng.integers(0, 4, size=(40, 8)), rng.integers(0, 4, size=(9, 6))
    whole = gap_weighted_kernel(S, T, 0.6, 3)
    monkeypatch.setattr(module, "_CHUNK_ELEMENTS", 1)
    np.testing.assert_allclose(gap_weighted_kernel(S, T, 0.6, 3), whole, rtol=1e-13)


def test_normalised_features_properties():
    rng = np.random.default_rng(4)
    strings = random_padded_strings(rng, 30, 10, 5, padding=-1)
    strings[0] = -1  # K(s, s) = 0 gives 0 features, never NaN
    features = StringKernelFeatures(decay=0.5, subsequence_length=3).fit(strings)
    gram = features.transform(strings)
    long_enough = (strings >= 0).sum(axis=1) >= 3
    np.testing.assert_allclose(gram.diagonal()[long_enough], 1.0, rtol=1e-12)
    np.testing.assert_allclose(gram, gram.T, rtol=1e-12, atol=1e-15)
    assert np.isfinite(gram).all()
    assert gram.min() >= 0 and gram.max() <= 1 + 1e-12
    assert not gram[0].any()
    np.testing.assert_array_equal(features.center_lengths_, (strings >= 0).sum(axis=1))


def test_unnormalised_transform_is_the_kernel_matrix():
    rng = np.random.default_rng(5)
    centres, strings = rng.integers(0, 4, size=(4, 7)), rng.integers(0, 4, size=(6, 9))
    features = StringKernelFeatures(decay=0.4, subsequence_length=2, normalize=False)
    raw = features.fit(centres).transform(strings)
    np.testing.assert_allclose(raw, gap_weighted_kernel(strings, centres, 0.4, 2))
    np.testing.assert_allclose(
        features.center_norms_, [brute_force_kernel(c, c, 0.4, 2) for c in centres]
    )


def test_list_input_equals_padded_array():
    rng = np.random.default_rng(6)
    lists = [list(rng.integers(0, 6, size=length)) for length in (10, 3, 7, 1, 0, 5)]
    padded = np.full((len(lists), 10), -3)
    for row, symbols in zip(padded, lists, strict=True):
        row[: len(symbols)] = symbols
    centres = [[0, 1, 2, 3], [5, 4, 3, 2, 1, 0, 1], [2, 2]]
    features = StringKernelFeatures(decay=0.6, subsequence_length=2).fit(centres)
    from_lists = features.transform(lists)
    assert from_lists.shape == (6, 3)
    np.testing.assert_allclose(from_lists, features.transform(padded), rtol=1e-13)
    assert from_lists.any()


@pytest.mark.parametrize(
    ("params", "error", "message"),
    [
        ({"decay": 1.5}, ValueError, r"decay=1\.5 must be in \(0, 1\]"),
        ({"decay": 0.0}, ValueError, "decay=0.0"),
        ({"decay": "0.5"}, TypeError, "decay='0.5'"),
        ({"subsequence_length": 0}, ValueError, "subsequence_length=0"),
        ({"subsequence_length": 2.0}, TypeError, "subsequence_length=2.0"),
        ({"subsequence_length": True}, TypeError, "subsequence_length=True"),
    ],
)
def test_bad_parameters(params, error, message):
    with pytest.raises(error, match=message):
        StringKernelFeatures(**params).fit([[0, 1, 2]])


def test_bad_input():
    features = StringKernelFeatures().fit([[0, 1, 2]])
    with pytest.raises(TypeError, match="integer"):
        features.transform(np.array([[0.0, 1.0, 2.0]]))
    with pytest.raises(TypeError, match="integer"):
        StringKernelFeatures().fit([[0.5, 1.0]])
    with pytest.raises(ValueError, match="2-D"):
        features.transform(np.array([0, 1, 2]))
    with pytest.raises(ValueError, match="1-D"):
        features.transform([[[0, 1]]])
    with pytest.raises(ValueError, match="at least one"):
        features.transform([])


def test_sklearn_clone_and_params():
    features = StringKernelFeatures(decay=0.3, subsequence_length=4, normalize=False)
    assert features.get_params() == {"decay": 0.3, "subsequence_length": 4, "normalize": False}
    copy = clone(features)
    assert copy.get_params() == features.get_params() and copy is not features
    copy.set_params(decay=0.9)
    assert copy.decay == 0.9 and features.decay == 0.3
    fitted = features.fit([[0, 1, 2, 3]])
    assert fitted is features and not hasattr(clone(features), "centers_")
