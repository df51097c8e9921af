"""Claims and their verdicts (psrcore.claims), on hand-made per-seed values."""

import numpy as np
import pytest

from psrcore.claims import band_claim, paired_claim

T_975_2 = 4.302652729911275  # Student's t quantile, 2 degrees of freedom


def test_paired_claim_holds_with_the_hand_computed_interval():
    a = {0: 1.0, 1: 2.0, 2: 3.0, 7: 9.0}  # seed 7 has no partner: left out
    b = {0: 2.0, 1: 3.5, 2: 4.0}
    mean_a, difference, low, high, n, verdict = paired_claim(a, b)
    differences = np.array([-1.0, -1.5, -1.0])
    half = T_975_2 * differences.std(ddof=1) / np.sqrt(3)
    assert mean_a == pytest.approx(2.0) and n == 3
    assert difference == pytest.approx(-7 / 6)
    assert (low, high) == pytest.approx((-7 / 6 - half, -7 / 6 + half))
    assert high < 0 and verdict == "holds"
    assert paired_claim(a, b, "greater")[-1] == "fails"


def test_paired_claim_covering_zero_is_undecided():
    a, b = {0: 1.0, 1: 3.0, 2: 1.5}, {0: 2.0, 1: 2.0, 2: 2.0}  # differences -1, 1, -0.5
    assert paired_claim(a, b)[-1] == "undecided"
    assert paired_claim(a, b, "greater")[-1] == "undecided"


def test_paired_claim_with_one_seed_is_undecided():
    _, difference, low, high, n, verdict = paired_claim({0: 1.0}, {0: 5.0})
    assert difference == -4.0 and n == 1 and np.isnan(low) and np.isnan(high)
    assert verdict == "undecided"
    with pytest.raises(ValueError, match="relation='lower' must be"):
        paired_claim({0: 1.0}, {0: 5.0}, "lower")


def test_band_claim_on_proportions_uses_the_wilson_interval():
    z2 = 1.959963984540054**2
    estimate, low, high, n, verdict = band_claim(np.ones(20), (0.8, 1.0), proportion=True)
    assert estimate == 1.0 and n == 20 and high == pytest.approx(1.0)
    assert low == pytest.approx(20 / (20 + z2))  # Wilson's lower end at 20 of 20: 0.839
    assert verdict == "holds"
    assert band_claim(np.ones(20), (0.9, 1.0), proportion=True)[-1] == "undecided"
    half = np.r_[np.ones(10), np.zeros(10)]
    assert band_claim(half, (0.8, 1.0), proportion=True)[-1] == "fails"


def test_band_claim_on_means():
    values = [3.9, 4.1, 4.0, np.nan]  # a missing seed does not count
    estimate, low, high, n, verdict = band_claim(values, (3.0, 5.0))
    half = T_975_2 * 0.1 / np.sqrt(3)
    assert (estimate, n) == (pytest.approx(4.0), 3)
    assert (low, high) == pytest.approx((4.0 - half, 4.0 + half))
    assert verdict == "holds"
    assert band_claim(values, (4.05, 6.0))[-1] == "undecided"
    assert band_claim(values, (5.0, 6.0))[-1] == "fails"
    assert band_claim([4.0], (3.0, 5.0))[-1] == "undecided"


def _tidy(rows, columns):
    import pandas as pd

    return pd.DataFrame(rows, columns=columns)


def test_inhand_claims_pair_the_seeds_of_the_two_feature_kinds_and_the_policies():
    from psrcore.experiments.claims import inhand_claims

    columns = ["method", "rank", "n_windows", "seed", "variant", "step", "metric", "value"]
    errors = {"string": [5.0, 6.0, 5.5], "rbf": [8.0, 9.0, 8.0]}
    filtering = _tidy(
        [
            (m, 5, 100, s, "selected", np.nan, "mean_abs_error_deg", errors[m][s])
            for m in errors
            for s in range(3)
        ]
        + [("string", 5, 100, 0, "selected", 1.0, "mean_abs_error_deg", 99.0)],  # a step row
        columns,
    )
    reached = {"informative": [1, 1, 1, 1], "random": [0, 1, 0, 0], "oracle": [1, 1, 1, 1]}
    goals = _tidy(
        [
            (m, 5, 100, s, "selected", p, g, "success", reached[p][g])
            for m in ("string", "rbf")
            for p in reached
            for s in range(3)
            for g in range(4)
        ],
        ["method", "rank", "n_windows", "seed", "variant", "policy", "goal", "metric", "value"],
    )
    table = {row[1]: row for row in inhand_claims(filtering, goals, 5, 100)}
    first = table["string-kernel filtering error (deg) < RBF's (rank 5, 100 windows)"]
    assert first[3] == pytest.approx(5.5) and first[4] == pytest.approx(-8.5 / 3)  # -3, -3, -2.5
    assert first[7] == 3 and first[8] == "holds"
    informative = table[
        "string TPSR, informative policy (selected): reaches the goals"
        " (share of seeds x goals in [0.8, 1.0])"
    ]
    # 12 goals of 12: Wilson's lower end 12 / (12 + 1.96^2) = 0.757, below the band's 0.8
    assert informative[3] == 1.0 and informative[7] == 12 and informative[8] == "undecided"
    assert informative[5] == pytest.approx(12 / (12 + 1.959963984540054**2))
    # every seed: 4 of 4 against 1 of 4, a difference of 0.75 with no spread
    better = table["string TPSR: informative policy reaches more goals than random"]
    assert better[4] == pytest.approx(0.75) and better[8] == "holds"
    level = table["string TPSR: oracle policy reaches more goals than informative"]
    assert level[4] == 0.0 and level[8] == "undecided"
    assert not any("averaged" in claim for claim in table)  # no averaged rows: not run


def test_compare_claims_read_the_ratio_to_memoryless():
    from psrcore.experiments.claims import compare_claims

    compare = _tidy(
        [("tiger", "tpsr_indicator", n, s, "tv_exact_ratio", v)
         for n, values in ((1000, [0.9, 1.3, 1.1]), (9000, [0.2, 0.25, 0.3]))
         for s, v in enumerate(values)]
        + [("inhand", "tpsr_indicator", 1000, 0, "tv_exact_ratio", np.nan)],
        ["world", "model", "train_size", "seed", "metric", "value"],
    )  # fmt: skip
    rows = compare_claims(compare)
    assert [(row[1].split(",")[1].strip(), row[8]) for row in rows] == [
        ("1000 steps: tpsr_indicator closer to the exact filter than memoryless", "undecided"),
        ("9000 steps: tpsr_indicator closer to the exact filter than memoryless", "holds"),
    ]


def test_compare_target_claims_take_the_model_best_on_validation():
    from psrcore.experiments.claims import compare_target_claims

    ratios = {  # (model, size) -> per-seed test ratios
        ("ngram", 10): [0.5, 0.6, 0.55], ("iohmm", 10): [1.2, 1.3, 1.25],
        ("ngram", 90): [0.30, 0.31, 0.29], ("iohmm", 90): [0.21, 0.19, 0.20],
        ("counted", 90): [0.1045, 0.0955, 0.1],
    }  # fmt: skip
    compare = _tidy(
        [("cheese", m, n, s, "tv_exact_ratio", v)
         for (m, n), values in ratios.items() for s, v in enumerate(values)],
        ["world", "model", "train_size", "seed", "metric", "value"],
    )  # fmt: skip
    selection = _tidy(
        [("cheese", "ngram", 10, 0.20, True), ("cheese", "iohmm", 10, 0.25, True),
         ("cheese", "iohmm", 10, 0.10, False),  # not chosen: does not count
         ("cheese", "ngram", 90, 0.20, True), ("cheese", "iohmm", 90, 0.15, True)],
        ["world", "method", "train_size", "score", "chosen"],
    )  # fmt: skip
    small, large = compare_target_claims(compare, selection)
    assert "(ngram)" in small[1] and small[8] == "holds"  # 0.55 [0.43, 0.67] < 1
    # iohmm at 90: per seed min(r - 0.1, r - 2c) = 0.001, -0.001, 0.0: covers 0
    assert "(iohmm)" in large[1] and large[3] == pytest.approx(0.0) and large[8] == "undecided"
    below = compare.assign(value=np.where(compare["model"] == "iohmm", 0.05, compare["value"]))
    assert compare_target_claims(below, selection)[1][8] == "holds"  # 0.05 <= 0.1: the first
