"""workflow/Snakefile through a real single-node Slurm cluster on this machine.

Starts munged, slurmctld and slurmd (Debian's munge and slurm-wlm) on localhost with a minimal slurm.conf
written into a temporary folder (free ports, its own munge key and socket, no cgroups: proctrack/linuxproc,
task/none, no accounting), runs the workflow with the shipped profile (workflow/profiles/slurm: every job
through sbatch, here two conversions per job, its state through the profile's status script), checks that
every job ran as a Slurm job and that the bundle equals `shapekit build`'s byte for byte, and shuts the
daemons down.

Where the daemons cannot start (not root, a package missing, a daemon that exits) it says exactly why and
exits 77 (skip), unless SHAPEKIT_REQUIRE_SLURM=1 (.ci/run sets it), which makes that a failure.
"""
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import workflow_support as ws  # noqa: E402
from python_test_support import skip  # noqa: E402

SNAKEMAKE = ws.require_tools()
PROFILE = os.path.join(os.path.dirname(ws.SNAKEFILE), "profiles", "slurm")
CARS = 3


class CannotStart(Exception):
    pass


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def tail(path, lines=15):
    try:
        with open(path, errors="replace") as f:
            return "".join(f.readlines()[-lines:])
    except OSError:
        return "(no log)"


def wait_for(predicate, seconds):
    deadline = time.time() + seconds
    while time.time() < deadline:
        if predicate():
            return True
        time.sleep(0.2)
    return False


def pid_alive(pid_file):
    """The pid in pid_file while that process runs (a zombie, a daemon nobody reaped, counts as ended)."""
    try:
        with open(pid_file) as f:
            pid = int(f.read().strip())
        with open(f"/proc/{pid}/stat") as f:
            return None if f.read().rsplit(")", 1)[1].split()[0] == "Z" else pid
    except (OSError, ValueError, IndexError):
        return None


class SlurmCluster:
    """munged + slurmctld + slurmd on localhost, everything under `root`. Raises CannotStart with the reason."""

    def __init__(self, root):
        self.root = root
        self.conf = os.path.join(root, "slurm.conf")
        self.env = {**os.environ, "SLURM_CONF": self.conf}
        self.pid_files = []

    def start(self):
        if os.geteuid() != 0:
            raise CannotStart("the daemons run as root (slurmd must start jobs as their user) and this test "
                              f"runs as uid {os.geteuid()}")
        for tool, package in (("munged", "munge"), ("slurmctld", "slurmctld (slurm-wlm)"),
                              ("slurmd", "slurmd (slurm-wlm)"), ("sbatch", "slurm-client (slurm-wlm)")):
            if not shutil.which(tool) and not os.path.exists("/usr/sbin/" + tool):
                raise CannotStart(f"{tool} not found (Debian package {package}; scripts/install-deps.sh)")
        r = self.root
        for d in ("munge", "state", "spool", "log"):
            os.makedirs(os.path.join(r, d))
        os.chmod(os.path.join(r, "munge"), 0o755)  # munged wants its socket's folder searchable by all
        key = os.path.join(r, "munge", "munge.key")
        with open(key, "wb") as f:
            f.write(os.urandom(1024))
        os.chmod(key, 0o400)
        self.socket = os.path.join(r, "munge", "munge.socket")
        munge_pid = os.path.join(r, "munge", "munged.pid")
        munge_log = os.path.join(r, "munge", "munged.log")
        status, out = ws.run([shutil.which("munged") or "/usr/sbin/munged", "--force", "--key-file", key,
                              "--socket", self.socket, "--pid-file", munge_pid, "--log-file", munge_log,
                              "--seed-file", os.path.join(r, "munge", "seed")])
        if status != 0 or not wait_for(lambda: pid_alive(munge_pid) and os.path.exists(self.socket), 10):
            raise CannotStart(f"munged did not start (exit {status}): {out.strip()} {tail(munge_log)}")
        self.pid_files.append(munge_pid)

        host = socket.gethostname().split(".")[0]
        with open("/proc/meminfo") as f:
            mem_mb = int(f.readline().split()[1]) // 1024
        ctld_port, slurmd_port = free_port(), free_port()
        with open(self.conf, "w") as f:
            f.write(f"""ClusterName=shapekit-test
SlurmctldHost={host}(127.0.0.1)
SlurmctldPort={ctld_port}
SlurmdPort={slurmd_port}
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket={self.socket}
SlurmUser=root
SlurmdUser=root
StateSaveLocation={r}/state
SlurmdSpoolDir={r}/spool
SlurmctldPidFile={r}/slurmctld.pid
SlurmdPidFile={r}/slurmd.pid
SlurmctldLogFile={r}/log/slurmctld.log
SlurmdLogFile={r}/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
MpiDefault=none
ReturnToService=2
SlurmctldTimeout=30
SlurmdTimeout=30
KillWait=5
NodeName={host} NodeAddr=127.0.0.1 CPUs={os.cpu_count()} RealMemory={mem_mb * 3 // 4} State=UNKNOWN
PartitionName=test Nodes={host} Default=YES MaxTime=INFINITE State=UP
""")
        for daemon, pid_file in (("slurmctld", "slurmctld.pid"), ("slurmd", "slurmd.pid")):
            exe = shutil.which(daemon) or "/usr/sbin/" + daemon
            args = [exe, "-f", self.conf] + (["-c"] if daemon == "slurmctld" else [])
            status, out = ws.run(args, env=self.env)
            pid_path = os.path.join(r, pid_file)
            log = os.path.join(r, "log", daemon + ".log")
            if status != 0 or not wait_for(lambda: pid_alive(pid_path), 10):
                raise CannotStart(f"{daemon} did not start (exit {status}): {out.strip()}\n{tail(log)}")
            self.pid_files.append(pid_path)

        def node_idle():
            status, out = ws.run(["sinfo", "-h", "-N", "-o", "%T"], env=self.env)
            return status == 0 and out.strip() == "idle"

        if not wait_for(node_idle, 30):
            status, out = ws.run(["sinfo", "-N", "-l"], env=self.env)
            raise CannotStart(f"the node did not come up idle: {out.strip()}\nslurmd: "
                              f"{tail(os.path.join(r, 'log', 'slurmd.log'))}")

    def stop(self):
        """`scontrol shutdown` stops slurmctld and slurmd; what still runs then (munged) gets SIGTERM."""
        if len(self.pid_files) > 1:
            ws.run(["scontrol", "shutdown"], env=self.env)
        for pid_file in reversed(self.pid_files):
            if "slurm" in os.path.basename(pid_file):
                wait_for(lambda: not pid_alive(pid_file), 15)
            pid = pid_alive(pid_file)
            if pid:
                os.kill(pid, signal.SIGTERM)
                if not wait_for(lambda: not pid_alive(pid_file), 10):
                    os.kill(pid, signal.SIGKILL)


class WorkflowOnSlurm(unittest.TestCase):
    def test_workflow_through_sbatch_equals_build(self):
        tmp = tempfile.mkdtemp(prefix="shapekit-slurm-")
        cluster = SlurmCluster(os.path.join(tmp, "slurm"))
        try:
            try:
                cluster.start()
            except CannotStart as e:
                if os.environ.get("SHAPEKIT_REQUIRE_SLURM") == "1":
                    self.fail(f"Slurm cluster did not start (SHAPEKIT_REQUIRE_SLURM=1): {e}")
                skip(f"no local Slurm cluster: {e}")
            inp = os.path.join(tmp, "input")
            ws.synth(inp, CARS)
            reference = os.path.join(tmp, "reference")
            ws.reference_build(inp, reference)
            root = os.path.join(tmp, "run")
            os.makedirs(root)
            config = os.path.join(root, "config.yaml")
            resources = {"convert": {"threads": 1, "mem_mb": 500, "runtime": 10, "timeout_s": 300},
                         "gather": {"threads": 1, "mem_mb": 500, "runtime": 10},
                         "report": {"threads": 1, "mem_mb": 500, "runtime": 10}}
            c = ws.write_config(config, inp, root, resources=resources)
            status, out = ws.run([SNAKEMAKE, "-s", ws.SNAKEFILE, "--configfile", config, "--profile", PROFILE,
                                  "--jobs", "4", "--latency-wait", "5", "--group-components", "convert=2"], cwd=root,
                                 env={**cluster.env, "CI": "true"})  # Snakemake 7 polls jobs every 10 s, 1 s with CI
            self.assertEqual(status, 0, out + tail(os.path.join(cluster.root, "log", "slurmctld.log")))

            # Every job was a Slurm job: the controller allocated one per two models (--group-components) and
            # one for the group of the whole-set rules (cluster, pca, landmarks, report).
            with open(os.path.join(cluster.root, "log", "slurmctld.log")) as f:
                allocated = sum("sched: Allocate JobId=" in line for line in f)
            self.assertEqual(allocated, (CARS + 1) // 2 + 1, out)
            logs = os.listdir(os.path.join(root, ".snakemake", "slurm_logs"))
            self.assertEqual(sorted({name.split("-")[0] for name in logs}),
                             ["convert", "whole_set"])

            self.assertEqual(ws.bundle_content(c["out"]), ws.bundle_content(reference))
            self.assertEqual(ws.landmark_table(c["out"]), ws.landmark_table(reference))
            m = ws.manifest(c["out"])
            self.assertTrue(m["complete"])
            self.assertEqual([x["status"] for x in m["cars"]], ["converted"] * CARS)
            self.assertTrue(os.path.exists(os.path.join(c["report"], "index.html")))
        finally:
            cluster.stop()
            shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    unittest.main()
