"""Rule inhand_point: the fitted TPSR (rule inhand_fit) on held-out sequences and in closed loop."""

from envs_drake.inhand import InHandParams, InHandWorld
from psrcore.artifacts import load_model
from psrcore.data import load_trajectories
from psrcore.experiments.inhand import read_point_chosen, run_point
from psrcore.selection import point_values
from psrcore.utils import limit_blas_threads, log_progress, log_to_file, write_table
from psrcore.utils.provenance import save_run_params

log = log_to_file(snakemake.log[0])
point = point_values(snakemake.params.point)
closed_loop = snakemake.params.closed_loop  # inhand.closed_loop_windows holds the point's size
plan_selection = snakemake.input.plan_selection[0] if closed_loop else None
chosen = read_point_chosen(
    snakemake.input.selection, plan_selection, point,
    snakemake.params.tune, snakemake.params.plan_tune, closed_loop,
)  # fmt: skip
log.info("sweep point %s, chosen on validation %s", point, chosen)
fitted, _ = load_model(snakemake.input.model)
with limit_blas_threads(snakemake.threads):
    trace = [t for path in snakemake.input.train for t in load_trajectories(path)]
    tests = [t for path in snakemake.input.test for t in load_trajectories(path)]
    params = snakemake.params

    def make_world(loop):  # loop j of the point's seed: its own closed-loop world seed
        return InHandWorld(InHandParams(seed=params.world_seed + loop, **params.world))

    tables = run_point(
        fitted, trace, tests, make_world, point, params.model, params.space, chosen,
        params.goals_max_steps, params.policies, log_progress("closed-loop steps"),
        params.test_loops,
    )  # fmt: skip
for name in ("filtering", "filtering_steps", "goals", "executions"):
    write_table(tables[name], snakemake.output[name])
tables["space"].save(snakemake.output.space)
save_run_params(
    snakemake.output.params, {**dict(snakemake.params.items()), "chosen": chosen}, snakemake.threads
)
