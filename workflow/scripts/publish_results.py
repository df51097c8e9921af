"""Rule publish_results: the run's results page copied to docs/results.md, its command named."""

from pathlib import Path

from psrcore.experiments.results_page import published_page
from psrcore.utils import atomic_path, log_to_file

log = log_to_file(snakemake.log[0])
page = published_page(Path(snakemake.input.page).read_text(), snakemake.params.configfiles)
with atomic_path(snakemake.output.page) as tmp:
    Path(tmp).write_text(page)
log.info("docs/results.md from %s (%d lines)", snakemake.input.page, page.count("\n"))
