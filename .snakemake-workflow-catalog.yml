# The Snakemake workflow catalog's description of this workflow
# (https://snakemake.github.io/snakemake-workflow-catalog/docs/catalog.html).
usage:
  mandatory-flags:
    desc: >-
      Give the number of cores; the default profile (workflow/profiles/default) sets the rest.
      Paper scale: --configfile config/paper.yaml.
    flags: --cores 2
  software-stack-deployment:
    conda: true
    apptainer: false
    apptainer+conda: false
  report: true
