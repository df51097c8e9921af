"""The in-hand experiment pipeline on a known POMDP standing in for the Drake world."""

import numpy as np
import pytest
from pandas import testing as pd_testing
from pomdp import RandomPOMDP

from psrcore.exceptions import UnseenObservationError
from psrcore.experiments.inhand import (
    DECLARATION,
    PAPER_GOALS,
    POLICIES,
    Goal,
    axis_error_deg,
    check_config,
    closed_loop_policy,
    data_seed,
    execute_goals,
    filtering_space,
    filtering_table,
    fit_model_and_space,
    goal_summary,
    is_end_confused,
    loop_world_seed,
    plan_selection,
    point_metrics,
    point_policies,
    point_training,
    run_plan_validation,
    run_point,
    split_data,
    summarise_goals,
    sweep,
    training_prefix,
)
from psrcore.planning.embedded import BeliefSpace

MODEL = {
    "rank": 3,
    "window": 2,
    "n_centers": 40,
    "obs_kernel": "delta",
    "features": "string",
    "subsequence_length": 2,
}
SPACE = {"n_neighbors": 5, "uncertainty_threshold": 0.9, "max_steps": 6}


class POMDPWorld:
    """step(action) -> (observation, label) with the hidden state as the label."""

    def __init__(self, pomdp, seed):
        self.pomdp, self.rng = pomdp, np.random.default_rng(seed)
        self.state = self.rng.choice(len(pomdp.initial), p=pomdp.initial)

    def step(self, action):
        self.state = self.rng.choice(3, p=self.pomdp.T[action, self.state])
        return self.rng.choice(3, p=self.pomdp.O[action, self.state]), float(self.state)


@pytest.fixture(scope="module")
def fitted():
    pomdp = RandomPOMDP(seed=0)
    [train] = training_prefix(pomdp.sample(20000, np.random.default_rng(1)), 16000, 2)
    return pomdp, *fit_model_and_space(train, MODEL, SPACE)


def test_axis_error_by_hand():
    # end over end is no error; 85 and -85 are 10 degrees apart as axes
    np.testing.assert_allclose(
        axis_error_deg([80.0, 10.0, 85.0, 0.0], [-100.0, -10.0, -85.0, 90.0]), [0, 20, 10, 90]
    )


def test_paper_goals():
    assert [g.name for g in PAPER_GOALS] == [
        "below -45",
        "over +60",
        "between -5 and +5",
        "over +85",
    ]
    np.testing.assert_array_equal(PAPER_GOALS[2]([-6.0, 0.0, 4.9, 5.0]), [0, 1, 1, 0])
    np.testing.assert_array_equal(PAPER_GOALS[0]([-50.0, -45.0]), [1, 0])


def test_training_prefix_gives_the_windows():
    trace = RandomPOMDP(seed=0).sample(100, np.random.default_rng(0))
    assert [len(t) for t in training_prefix([trace, trace], 120, 5)] == [100, 38]  # 91 + 29 windows
    with pytest.raises(ValueError, match="n_windows=95 exceeds the 91 windows of the trace"):
        training_prefix(trace, 95, 5)


def test_each_seed_trains_on_its_own_episodes_of_the_pool():
    pool = [RandomPOMDP(seed=0).sample(30, np.random.default_rng(i)) for i in range(12)]

    def drawn(seed):
        train = point_training(pool, {"seed": seed, "n_windows": 66}, 5)
        return [
            next(
                i
                for i, e in enumerate(pool)
                if np.array_equal(e.observations[: len(t)], t.observations)
            )
            for t in train
        ], [len(t) for t in train]

    # 21 windows per 30-step episode: 3 whole episodes and 3 windows (12 steps) of a fourth
    assert drawn(0) == (np.random.default_rng(0).permutation(12)[:4].tolist(), [30, 30, 30, 12])
    assert drawn(0)[0] != drawn(1)[0]


def test_filtering_labels_track_the_hidden_state(fitted):
    pomdp, model, space = fitted
    tests = [pomdp.sample(200, np.random.default_rng(seed)) for seed in (7, 8)]
    table = filtering_table(model, space, tests)
    assert len(table) == 400 and set(table["sequence"]) == {0, 1}
    np.testing.assert_allclose(table["abs_error"], (table.true_label - table.embedded_label).abs())
    assert (table["axis_error"] <= np.minimum(table["abs_error"], 90.0) + 1e-9).all()
    # better than always answering the most common state
    majority = np.bincount(np.concatenate([t.labels for t in tests])).argmax()
    assert table["abs_error"].mean() < np.abs(table["true_label"] - majority).mean()


def test_closed_loop_execution(fitted):
    pomdp, model, space = fitted
    goals = (Goal("state 2", low=1.5), Goal("state 0", high=0.5))
    executions = execute_goals(
        model, space, POMDPWorld(pomdp, 3), goals, max_steps=40, initial_label=2
    )
    summary = goal_summary(executions)
    assert list(summary["goal"]) == ["state 2", "state 0"]
    start_label = 2
    for _, row in summary.iterrows():
        rows = executions[executions.goal_index == row.goal_index]
        assert row.success == rows["reached"].iloc[-1]
        assert row.success == goals[row.goal_index](rows["label"].iloc[-1])
        assert np.isnan(row.steps) or row.steps == len(rows)
        assert row.held_at_start == goals[row.goal_index](start_label)
        start_label = rows["label"].iloc[-1]
    assert summary["held_at_start"].iloc[0] == 1  # the run starts in state 2
    assert summary["success"].sum() >= 1


def test_restarting_update_on_a_failed_normaliser_or_an_unseen_action(fitted):
    _, model, _ = fitted
    b = model.initial_state()

    def update(state, action, observation):
        return model.update(state, action, observation, on_invalid="restart", return_restart=True)

    state, restarted = update(-b, 0, 0)  # b_inf @ (B (-b)) < 0
    assert restarted and np.allclose(state, b)
    state, restarted = update(b, 0, 0)
    assert not restarted and state @ model.b_inf_ == pytest.approx(1.0)
    state, restarted = update(b, 5, 0)  # action 5 is not in the training data
    assert restarted and np.allclose(state, b)
    with pytest.raises(UnseenObservationError):
        update(b, 0, 9)  # any other error still stops: no centre carries observation 9


def test_goal_summary_counts_seeds_reaching_goals_and_end_confusions():
    import pandas as pd

    # seed 0 reaches goals 0-2 (3 of 4) but goal 1 already held; seed 1 reaches goal 0 only
    metrics = {
        "success": {0: [1, 1, 1, 0], 1: [1, 0, 0, 0]},
        "held_at_start": {0: [0, 1, 0, 0], 1: [0, 0, 0, 0]},
        "pushes": {0: [2, 1, 4, 10], 1: [3, 10, 10, 10]},
        "steps_past_60": {0: [2, 0, 1, 3], 1: [1, 1, 0, 0]},
        "end_confused": {0: [1, 0, 0, 2], 1: [0, 0, 0, 0]},
    }
    rows = [
        {
            "method": "rbf",
            "rank": 5,
            "n_windows": 10,
            "seed": seed,
            "goal_index": g,
            "goal": f"g{g}",
            "metric": metric,
            "value": v,
        }
        for metric, per_seed in metrics.items()
        for seed, values in per_seed.items()
        for g, v in enumerate(values)
    ]
    summary = summarise_goals(pd.DataFrame(rows), max_steps=20).set_index("goal")
    assert summary["goal_index"].tolist() == list(range(10))
    shares = {
        "at least 3 of 4": 0.5,  # seed 0
        "at least 4 of 4": 0.0,
        "at least 3 of 4 not held at start": 0.0,  # seed 0 has 2 goals not held at start
        "at least 4 of 4 not held at start": 0.0,
        "every goal not held at start": 0.0,  # seed 0 missed goal 3, seed 1 goals 1-3
    }
    for goal, share in shares.items():
        assert summary.loc[goal, "success_rate"] == share
        assert summary.loc[goal, "success_rate_seeds"] == 2
    assert summary["success_rate"].iloc[:4].tolist() == [1.0, 0.5, 0.5, 0.0]
    assert summary["pushes"].iloc[:4].tolist() == [2.5, 5.5, 7.0, 10.0]
    # end confusion per seed: 3 of 6 steps past 60 deg, and 0 of 2
    confusion = summary.loc["end confusion past 60"]
    assert confusion["end_confusion_rate"] == pytest.approx(0.25)
    assert confusion["end_confusion_rate_seeds"] == 2 and np.isnan(confusion["success_rate"])
    low, high = confusion[["end_confusion_rate_ci95_low", "end_confusion_rate_ci95_high"]]
    assert 0 <= low <= 0.25 <= high <= 1
    assert (summary["success_rate_ci95_low"].dropna() >= 0).all()
    assert (summary["success_rate_ci95_high"].dropna() <= 1).all()
    # the two runs as two closed loops of one seed: the same summary (a run is a loop)
    loops = pd.DataFrame(rows).assign(loop=lambda t: t["seed"], seed=0)
    pd.testing.assert_frame_equal(summarise_goals(loops, max_steps=20).set_index("goal"), summary)


def test_end_confusion_by_hand():
    # more than 90 degrees off, modulo 360: pointing the other end
    np.testing.assert_array_equal(
        is_end_confused([85.0, 85.0, 70.0, -80.0, 0.0], [-85.0, 30.0, -25.0, 100.0, 90.0]),
        [True, False, True, True, False],
    )


def test_closed_loop_policies(fitted):
    pomdp, model, space = fitted
    goals = (Goal("state 2", low=1.5),)
    for name in POLICIES:
        runs = []
        for _ in range(2):
            world = LabelledPOMDPWorld(pomdp, 3)
            policy = closed_loop_policy(name, model, space, world, seed=5)
            runs.append(execute_goals(model, space, world, goals, 15, policy=policy))
        pd_testing.assert_frame_equal(runs[0], runs[1])  # same world and policy seeds, same run
        if name != "informative":  # only the informative policy pushes for information
            assert not runs[0]["informative"].any()
    with pytest.raises(ValueError, match="policy='greedy' must be one of"):
        closed_loop_policy("greedy", model, space)


def test_fig4_draws_the_first_four_held_out_sequences(tmp_path):
    import matplotlib.image
    import pandas as pd

    from psrcore.experiments.inhand_figures import plot_filtering_and_goals

    filtering = pd.DataFrame(
        {
            "sequence": np.repeat(np.arange(6), 3),
            "step": np.tile([1, 2, 3], 6),
            "true_label": 0.0,
            "embedded_label": 1.0,
        }
    )
    executions = pd.DataFrame({"goal_index": [0, 0, 1], "label": [-30.0, -50.0, 70.0]})
    path = tmp_path / "fig4.png"
    plot_filtering_and_goals(filtering, executions, PAPER_GOALS, path)
    height = matplotlib.image.imread(path).shape[0]
    assert height == round(2.4 * (4 + 1) * 110)  # 4 sequence panels + the closed loop
    per_policy = pd.concat(
        [executions.assign(policy=name, informative=name == "informative", embedded_label=0.0)
         for name in ("paper", "informative")]
    )  # fmt: skip
    plot_filtering_and_goals(filtering, per_policy, PAPER_GOALS, path)
    assert matplotlib.image.imread(path).shape[0] == round(2.4 * (4 + 2) * 110)


def test_robust_limits_keep_far_states_from_squeezing_the_rest():
    from psrcore.experiments.inhand_figures import _robust_limits

    xy = np.vstack([np.random.default_rng(0).uniform(0, 1, size=(1000, 2)), [[1e6, -1e6]]])
    (x_low, x_high), (y_low, y_high) = _robust_limits(xy)
    assert -0.1 < x_low < 0.05 and 0.95 < x_high < 1.1
    assert -0.1 < y_low < 0.05 and 0.95 < y_high < 1.1


class LabelledPOMDPWorld(POMDPWorld):
    """The POMDP world whose hidden state is read out as the marker angle (the start label)."""

    def marker_angle_deg(self):
        return float(self.state)


def test_plan_validation_scores_the_goals_not_held_in_each_world(fitted):
    pomdp, *_ = fitted
    [train] = training_prefix(pomdp.sample(20000, np.random.default_rng(1)), 16000, 2)
    goals = (Goal("state 2", low=1.5), Goal("state 0", high=0.5), Goal("state 1", 0.5, 1.5))
    point = {"features": "string", "rank": 3, "n_windows": 16000, "seed": 0, "n_neighbors": 4}
    model = {k: v for k, v in MODEL.items() if k not in ("features", "rank")}
    space = {k: v for k, v in SPACE.items() if k != "n_neighbors"}
    model_fit, space_fit = fit_model_and_space([train], {**MODEL, "random_state": 0},
                                               {**space, "n_neighbors": 4})  # fmt: skip
    scores = run_plan_validation(
        model_fit, [train], lambda i: LabelledPOMDPWorld(pomdp, 10 + i), 3, point, model, space,
        {}, 10, goals,
    )  # fmt: skip
    assert set(scores["n_neighbors"]) == {4} and set(scores["method"]) == {"string"}
    rates = scores[scores["metric"] == "new_goal_success_rate"].set_index("world")["value"]
    assert list(rates.index) == [0, 1, 2]
    # by hand from each world's closed loop: goals not already held, and reached
    for world, rate in rates.items():
        env = LabelledPOMDPWorld(pomdp, 10 + world)
        start = env.marker_angle_deg()
        run = execute_goals(model_fit, space_fit, env, goals, 10, None, start,
                            closed_loop_policy("informative", model_fit, space_fit))  # fmt: skip
        before, needed, reached = start, 0, 0
        for index, goal in enumerate(goals):
            labels = run.loc[run["goal_index"] == index, "label"]
            if not goal(before):
                needed += 1
                reached += bool(goal(labels.iloc[-1]))
            before = labels.iloc[-1]
        assert rate == (reached / needed if needed else pytest.approx(np.nan, nan_ok=True))


def test_plan_selection_pools_seeds_and_worlds_and_breaks_ties_to_the_first():
    import pandas as pd

    def table(features, seed, n_neighbors, rates):
        return pd.DataFrame(
            {
                "method": features, "rank": 5, "n_windows": 100, "seed": seed,
                "n_neighbors": n_neighbors, "world": range(len(rates)),
                "metric": "new_goal_success_rate", "value": rates,
            }
        )  # fmt: skip

    tables = [
        table("rbf", 0, "10", [1.0, 0.5]),
        table("rbf", 0, "30", [1.0, np.nan]),  # a world whose goals all held is skipped
        table("rbf", 1, "10", [0.5, 0.5]),
        table("rbf", 1, "30", [0.25, 1.0]),
        table("string", 0, "10", [0.5]),
        table("string", 0, "30", [0.5]),
    ]
    selection = plan_selection(tables, ["n_neighbors"]).set_index(["method", "n_neighbors"])
    assert selection["score"].to_dict() == {
        ("rbf", "10"): pytest.approx(2.5 / 4),
        ("rbf", "30"): pytest.approx(2.25 / 3),
        ("string", "10"): 0.5,
        ("string", "30"): 0.5,
    }
    assert selection["chosen"].to_dict() == {
        ("rbf", "10"): False, ("rbf", "30"): True, ("string", "10"): True, ("string", "30"): False
    }  # fmt: skip
    assert plan_selection([], ["n_neighbors"]).empty


def test_every_goal_not_held_at_start_counts_a_run_that_starts_inside_a_goal():
    import pandas as pd

    # seed 0 starts inside goal 0 and reaches the other 3; seed 1 misses its last goal
    metrics = {"success": {0: [1, 1, 1, 1], 1: [1, 1, 1, 0]},
               "held_at_start": {0: [1, 0, 0, 0], 1: [0, 0, 0, 0]}}  # fmt: skip
    rows = [
        {"method": "string", "rank": 5, "n_windows": 10, "seed": seed, "goal_index": g,
         "goal": f"g{g}", "metric": metric, "value": v}
        for metric, per_seed in metrics.items()
        for seed, values in per_seed.items()
        for g, v in enumerate(values)
    ]  # fmt: skip
    summary = summarise_goals(pd.DataFrame(rows), max_steps=20).set_index("goal")
    assert summary.loc["every goal not held at start", "success_rate"] == 0.5  # seed 0
    assert summary.loc["at least 4 of 4 not held at start", "success_rate"] == 0.0
    assert summary.loc["at least 4 of 4", "success_rate"] == 0.5


def test_learning_closed_loop_replans_with_its_own_transitions(fitted):
    pomdp, model, space = fitted
    goals = (Goal("state 2", low=1.5), Goal("state 0", high=0.5))
    learning = BeliefSpace(**{**SPACE, "learn_transitions": True}).embed(
        space.states_, space.labels_, space.actions_, space.successors_
    )
    runs = [execute_goals(model, learning, POMDPWorld(pomdp, 3), goals, 15) for _ in range(2)]
    pd_testing.assert_frame_equal(runs[0], runs[1])  # the experience is the run's own
    learned = learning.q_values_.copy()
    learning.plan(goals[-1])  # without the run's transitions
    assert not np.array_equal(np.nan_to_num(learned), np.nan_to_num(learning.q_values_))


def test_a_point_without_closed_loops_writes_goal_tables_without_rows(fitted):
    pomdp, *_ = fitted
    [train] = training_prefix(pomdp.sample(20000, np.random.default_rng(1)), 16000, 2)
    point = {"features": "string", "rank": 3, "n_windows": 16000, "seed": 0, "variant": "selected"}
    model = {k: v for k, v in MODEL.items() if k not in ("features", "rank")}
    tests = [pomdp.sample(30, np.random.default_rng(7))]
    tables = run_point(
        fitted[1], [train], tests, lambda j: LabelledPOMDPWorld(pomdp, j), point, model, SPACE,
        {}, 5, policies=[], n_loops=3,
    )  # fmt: skip
    assert len(tables["filtering"]) and tables["goals"].empty and tables["executions"].empty
    assert {"policy", "loop", "goal", "metric", "value"} <= set(tables["goals"].columns)
    assert {"policy", "loop", "step", "label", "reached"} <= set(tables["executions"].columns)


def small_config():
    """A config ``inhand`` of 2 features x 1 rank x 2 sizes (closed loops at 28) x 2 seeds; the
    chunks hold 2 x (20 - 2 * 3 + 1) = 30 windows."""
    data = {"seed": 5, "validation_seed": 1005, "test_seed": 2005, "train_chunks": 1,
            "episodes_per_chunk": 2, "actions_per_episode": 20, "validation_sequences": 1,
            "validation_loops": 3, "test_sequences": 2, "test_actions": 8,
            "test_loops": 2}  # fmt: skip
    section = {
        "world": {}, "data": data, "features": ["rbf", "string"], "ranks": [3],
        "n_windows": [20, 28], "closed_loop_windows": [28], "seeds": [0, 1],
        "model": {"window": 3, "n_centers": 12},
        "tune": {"observation_bandwidth": [2.5, "median"]},
        "paper_rules": ["observation_bandwidth", "learn_transitions", "all"],
        "policies": ["averaged", "paper"],
        "plan_tune": {"n_neighbors": [3, 4], "learn_transitions": [False, True]},
        "space": {"uncertainty_threshold": 20.0, "transition_label_gap": 20.0,
                  "policy_neighbors": 4},
        "figures": {"rank": 3, "n_windows": 28, "seed": 0},
    }  # fmt: skip
    return {"inhand": section}


def test_the_sweep_has_every_stage_s_points():
    swept = sweep(small_config())
    test = swept.test
    assert list(test.columns) == ["features", "rank", "n_windows", "seed", "variant"]
    # 4 variants at the closed-loop size; the planning-only paper_learn_transitions not at 20
    assert len(test) == 2 * 2 * 4 + 2 * 2 * 3
    assert set(test.loc[test["n_windows"] == 20, "variant"]) == {
        "selected", "paper_observation_bandwidth", "paper_all"
    }  # fmt: skip
    assert len(swept.validation) == 8 * 2 and "observation_bandwidth" in swept.validation
    plan = swept.named["plan"]
    assert len(plan) == 4 * 2 * 2 and set(plan["n_windows"]) == {28}
    assert list(plan.columns[-2:]) == ["n_neighbors", "learn_transitions"]
    assert len(swept.named["closed_loop"]) == 16
    figure = swept.named["figure"]
    assert figure[["features", "variant"]].values.tolist() == [
        ["rbf", "selected"], ["string", "selected"]
    ]  # fmt: skip
    assert list(swept.point_sets()) == ["test", "validation", "plan", "closed_loop", "figure"]


def test_the_rules_values_come_from_the_config():
    section = small_config()["inhand"]
    assert split_data(section) == {
        "train": ["results/inhand/data/train~0.npz"],
        "validation": ["results/inhand/data/validation~0.npz"],
        "test": ["results/inhand/data/test~0.npz", "results/inhand/data/test~1.npz"],
    }
    assert data_seed(section, "test", "1") == 2006
    # loop j of seed s: test_seed + 10000 + s * test_loops + j
    assert loop_world_seed(section, "1") == 12005 + 2
    # the filtering stage takes each plan setting's first candidate
    assert filtering_space(section) == {**section["space"], "n_neighbors": 3,
                                        "learn_transitions": False}  # fmt: skip
    assert point_policies(section, "selected", "28") == ["averaged", "paper"]
    assert point_policies(section, "paper_all", 28) == ["paper"]
    assert point_policies(section, "selected", "20") == []
    metrics = point_metrics(section)
    assert metrics({"n_windows": 28}) == DECLARATION.metric_names()
    assert "goal_success_rate" not in metrics({"n_windows": 20})


def _with(path, value):
    config = small_config()
    *parents, last = path
    node = config["inhand"]
    for key in parents:
        node = node[key]
    if value is None:
        del node[last]
    else:
        node[last] = value
    return config


@pytest.mark.parametrize(
    ("path", "value", "message"),
    [
        (["tune", "width"], [1.0], "config key inhand.tune.width is not tunable"),
        (["paper_rules"], ["decay"], "inhand.paper_rules: 'decay' must be one of"),
        (["plan_tune"], {}, r"config key inhand.space.n_neighbors is missing: give it \(an"),
        (["data", "validation_sequences"], 0, "the inhand validation split is empty"),
        (["data", "validation_seed"], 5,
         r"inhand validation seeds \[5, 6\) overlap the train seeds \[5, 6\)"),
        # the closed loops of 2 seeds x 2 loops take test_seed + 10000 ... + 3
        (["data", "validation_seed"], 12008,
         r"inhand closed loop seeds \[12005, 12009\) overlap the validation seeds"),
        (["n_windows"], [20, 31], r"n_windows=31 must be in \[inhand.model.n_centers=12, 30\]"),
        (["n_windows"], [11, 28], r"inhand.n_windows=11 must be in \[inhand.model.n_centers=12"),
        (["figures", "rank"], 4, r"inhand.figures.rank=4 must be one of inhand.ranks=\[3\]"),
        (["figures", "seed"], 2, "inhand.figures.seed=2 must be one of inhand.seeds"),
        (["closed_loop_windows"], [21],
         "inhand.closed_loop_windows=21 must be one of inhand.n_windows"),
        (["figures", "n_windows"], 20,
         r"inhand.figures.n_windows=20 must be one of inhand.closed_loop_windows=\[28\]"),
    ],
)  # fmt: skip
def test_a_bad_config_stops_with_its_key(path, value, message):
    with pytest.raises(ValueError, match=message):
        check_config(_with(path, value))
    with pytest.raises(ValueError, match=message):
        sweep(_with(path, value))


def test_closed_loops_default_to_every_size():
    swept = sweep(_with(["closed_loop_windows"], None))
    assert set(swept.named["plan"]["n_windows"]) == {20, 28}
    assert len(swept.test) == 2 * 2 * 2 * 4
