# Snakemake 7 profile for Slurm: every job goes through sbatch with the threads, memory and run time its rule
# declares (workflow/config.yaml, resources). Use: snakemake -s workflow/Snakefile --profile workflow/profiles/slurm
# ({name}: the rule, or "whole_set" for the group of the whole-set jobs.) Relative script paths here are the profile folder's (Snakemake resolves them).
cluster: "sbatch --parsable --job-name=shapekit-{name} --cpus-per-task={threads} --mem={resources.mem_mb} --time={resources.runtime} --output=.snakemake/slurm_logs/{name}-%j.log"
cluster-status: status.py
cluster-cancel: scancel
jobs: 500                # jobs queued or running at once
max-jobs-per-second: 20  # sbatch calls per second
max-status-checks-per-second: 2
latency-wait: 60         # a shared file system may show a job's outputs late
rerun-incomplete: true   # a job killed mid-run (its node lost) is rerun; its finished steps are kept
keep-going: true
printshellcmds: true
