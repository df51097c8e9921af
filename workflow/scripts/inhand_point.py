"""Rule inhand_point: fit, embed, filter the held-out sequences, run the goals in closed loop."""

from envs_drake.inhand import InHandParams, InHandWorld
from psrcore.data import load_trajectories
from psrcore.experiments.inhand import (
    PAPER_GOALS,
    execute_goals,
    filtering_rows,
    filtering_table,
    fit_model_and_space,
    goal_rows,
    goal_summary,
    training_prefix,
)
from psrcore.utils import (
    limit_blas_threads,
    log_progress,
    log_to_file,
    save_run_params,
    write_table,
)

log = log_to_file(snakemake.log[0])
point = {
    key: value.item() if hasattr(value, "item") else value
    for key, value in snakemake.params.point.items()
}
log.info("sweep point %s", point)
with limit_blas_threads(snakemake.threads):
    trace = [t for path in snakemake.input.train for t in load_trajectories(path)]
    tests = [t for path in snakemake.input.test for t in load_trajectories(path)]
    train = training_prefix(trace, point["n_windows"], snakemake.params.model["window"])
    model_params = {
        **snakemake.params.model,
        "features": point["features"],
        "rank": point["rank"],
        "random_state": point["seed"],
    }
    model, space = fit_model_and_space(train, model_params, snakemake.params.space)
    steps = filtering_table(model, space, tests)
    world = InHandWorld(InHandParams(seed=snakemake.params.world_seed, **snakemake.params.world))
    executions = execute_goals(
        model,
        space,
        world,
        PAPER_GOALS,
        snakemake.params.goals_max_steps,
        progress=log_progress("closed-loop steps"),
        initial_label=world.marker_angle_deg(),
    )
write_table(steps, snakemake.output.filtering_steps)
write_table(filtering_rows(steps, point), snakemake.output.filtering)
write_table(executions, snakemake.output.executions)
write_table(goal_rows(goal_summary(executions), point), snakemake.output.goals)
space.save(snakemake.output.space)
save_run_params(snakemake.output.params, snakemake.params, snakemake.threads)
