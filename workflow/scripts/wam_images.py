"""Rule wam_images: depth images of Figs. 4, 5C and 5D from the figure point's HSE-PSR."""

from psrcore.experiments.wam import DECLARATION, load_chunk, run_figure_images
from psrcore.selection import read_chosen
from psrcore.utils import limit_blas_threads, log_to_file, save_npz

log = log_to_file(snakemake.log[0])
params = snakemake.params
point = dict(params.point)
chosen = read_chosen(snakemake.input.selection, DECLARATION, point, snakemake.params.tune)
log.info("figure point %s, chosen on validation %s", point, chosen)
with limit_blas_threads(snakemake.threads):
    train = [load_chunk(path)[0] for path in snakemake.input.train]
    tests, shapes = zip(*(load_chunk(path) for path in snakemake.input.test), strict=True)
    images = run_figure_images(
        train, tests, point, params.model, params.evaluation, chosen,
        params.image_steps, params.fig4_steps,
    )  # fmt: skip
metadata = {**point, **chosen}
save_npz(snakemake.output.images, {**images, "image_shape": shapes[0]}, metadata=metadata)
