# Software environment of the rules that need psrcore only (used with --sdm conda).
# Same pins as constraints.txt, which the default .venv run uses. PSR_WORKBENCH_ROOT is set by
# workflow/rules/cluster.smk (the project folder, wherever Snakemake copies this file).
channels:
  - conda-forge
  - nodefaults
dependencies:
  - python=3.11
  - numpy=2.4.6
  - scipy=1.17.1
  - scikit-learn=1.9.1
  - pandas=3.1.2
  - matplotlib-base=3.11.2
  - threadpoolctl=3.8.0
  - tabulate=0.10.0
  - pyyaml=6.0.4
  - pyarrow=26.0.1
  - tqdm=4.70.1
  - pip
  - pip:
      - -e ${PSR_WORKBENCH_ROOT}
