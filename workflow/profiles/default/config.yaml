# Local runs: `make run`, and plain `snakemake` from the repository root, which finds
# workflow/Snakefile and this profile beside it (Snakemake's default workflow profile is
# profiles/default next to the Snakefile). rerun-incomplete reruns the jobs a killed run left
# half done; workflow/rules/resume.smk removes the stale lock such a run leaves.
cores: 2
printshellcmds: true
rerun-incomplete: true
keep-going: false
