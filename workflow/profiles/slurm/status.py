#!/usr/bin/env python3
"""Snakemake --cluster-status for Slurm: prints running, success or failed for a job id (sbatch --parsable's
"ID" or "ID;CLUSTER"). A job lost with its node is "failed" (so Snakemake reruns it) rather than waited on
forever. Reads scontrol (jobs the controller still holds, MinJobAge) and falls back to sacct (accounting)."""
import subprocess
import sys

RUNNING = {"PENDING", "CONFIGURING", "RUNNING", "COMPLETING", "SUSPENDED", "REQUEUED", "REQUEUE_HOLD",
           "REQUEUE_FED", "RESIZING", "SIGNALING", "STAGE_OUT", "STOPPED", "RESV_DEL_HOLD"}


def state(job):
    """The job's state; "UNKNOWN" when Slurm does not know the job, None when Slurm cannot be asked."""
    r = subprocess.run(["scontrol", "show", "job", "-o", job], capture_output=True, text=True)
    if r.returncode == 0:
        for field in r.stdout.split():
            if field.startswith("JobState="):
                return field.split("=", 1)[1]
    unknown = "Invalid job id" in r.stderr
    r = subprocess.run(["sacct", "-n", "-X", "-P", "-o", "State", "-j", job], capture_output=True, text=True)
    if r.returncode == 0 and r.stdout.strip():
        return r.stdout.split()[0]
    return "UNKNOWN" if unknown else None


job = sys.argv[1].split(";")[0]
s = state(job)
if s is None or s in RUNNING:  # None: the controller did not answer this time; ask again later
    print("running")
elif s == "COMPLETED":
    print("success")
else:  # FAILED, TIMEOUT, CANCELLED, NODE_FAIL, OUT_OF_MEMORY, BOOT_FAIL, DEADLINE, PREEMPTED, UNKNOWN
    # (UNKNOWN: neither the controller nor accounting holds it any more). Snakemake removes the job's
    # outputs and goes on with the others (keep-going); the next run reruns it, and its build cache keeps
    # whatever steps the job had finished.
    print("failed")
