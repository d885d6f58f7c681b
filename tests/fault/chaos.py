#!/usr/bin/python3
"""Chaos test (docs/running.md "Output-directory lock", "Restart"): a run SIGKILLed at random moments and
restarted until done equals the uninterrupted run.

usage: chaos.py LAMINA H5_READBACK WORK_DIR [--ranks N] [--steps N] [--kills N] [--seed S]

1. The reference: the case CASE (a tiny tube, FaCSI, checkpoint.every = 1, output.every = 4) run without
   interruption for --steps steps on --ranks ranks in WORK_DIR/ref.
2. The chaos run in WORK_DIR/chaos: started, then SIGKILLed (mpiexec and every rank, the whole process group) at a
   random moment, and restarted with `--restart latest --force` (or fresh with `--force` while no checkpoint exists),
   --kills times (asserted: all of them before the run ends); the moments are drawn so that they fall during time steps, output writes, checkpoint writes
   (a checkpoint_*.h5.tmp exists) and renames: half of the kills wait for a random delay, the other half poll the
   directory and kill as soon as a checkpoint temp file or a new XDMF step appears (after a random 0-20 ms). Then
   the run goes on to the end.
3. Asserted: the final checkpoint's datasets and attributes equal the reference's bit for bit (timings excluded:
   none are stored); steps.csv has the steps 1..N once each, in order, and its physics columns (everything but the
   wall-clock columns) equal the reference's exactly; newton.csv has the same rows as the reference's (attempts and
   iterations) for every step, timing columns excluded; each probe file has the reference's rows; every .xdmf lists
   the reference's steps (step 0 and every output.every-th) and every dataset it lists reads back (H5_READBACK);
   no *.tmp* file is left; run.json says completed.
Exit status 0 if everything holds; prints the interruptions (when, what was happening) and the time.
"""
import argparse
import csv
import glob
import os
import random
import re
import shutil
import signal
import subprocess
import sys
import time

import h5py
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from xdmf_items import xdmf_items  # noqa: E402

CASE = """[mesh]
n_circ = 8
n_axial = 2
n_radial_lumen = 1
n_radial_layer = 1
[time]
dt = 5e-4
end = {end}
[output]
directory = out
every = 4
[checkpoint]
every = 1
keep = 2
[probe]
angles = 0
"""
# wall-clock columns of steps.csv / newton.csv (they differ between any two runs)
TIMING = re.compile(r"seconds")


def args():
    p = argparse.ArgumentParser()
    p.add_argument("lamina")
    p.add_argument("h5_readback")
    p.add_argument("work")
    p.add_argument("--ranks", type=int, default=2)
    p.add_argument("--steps", type=int, default=200)
    p.add_argument("--kills", type=int, default=20)
    p.add_argument("--seed", type=int, default=20261225)
    a = p.parse_args()
    a.lamina, a.h5_readback, a.work = (os.path.abspath(x) for x in (a.lamina, a.h5_readback, a.work))
    return a


A = args()
ENV = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
           OMPI_MCA_rmaps_base_oversubscribe="1")
FAILURES = []


def fail(msg):
    FAILURES.append(msg)
    print("chaos: FAIL: " + msg, flush=True)


def command(d, extra):
    cmd = [A.lamina, "run", os.path.join(d, "case.ini")] + extra  # the absolute path marks its ranks
    return (["mpiexec", "-n", str(A.ranks)] + cmd) if A.ranks > 1 else cmd


def start(d, extra, log):
    return subprocess.Popen(command(d, extra), cwd=d, env=ENV, stdout=log, stderr=subprocess.STDOUT,
                            start_new_session=True)


def prepare(name):
    d = os.path.join(A.work, name)
    shutil.rmtree(d, ignore_errors=True)
    os.makedirs(d)
    with open(os.path.join(d, "case.ini"), "w") as f:
        f.write(CASE.format(end=A.steps * 5e-4))
    return d


def checkpoints(out):
    return sorted(glob.glob(os.path.join(out, "checkpoint_*.h5")))


def activity(out):
    """What the run is doing now, from the files of its output directory."""
    if glob.glob(os.path.join(out, "checkpoint_*.tmp")) or glob.glob(os.path.join(out, "checkpoint_*.h5.tmp")):
        return "checkpoint write"
    if glob.glob(os.path.join(out, "*.tmp.*")):
        return "run.json/run.ini write"
    return "step or output"


def last_step(out):
    try:
        with open(os.path.join(out, "steps.csv")) as f:
            rows = f.read().splitlines()
        return rows[-1].split(",")[0] if len(rows) > 1 else "0"
    except OSError:
        return "-"


def ranks_of(d):
    """PIDs of the processes whose command line names d's case (Open MPI starts the ranks in process groups of
    their own, so a kill of mpiexec's group does not reach them)."""
    marker = os.path.join(d, "case.ini")
    pids = []
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            cmd = open("/proc/%s/cmdline" % pid, "rb").read().decode(errors="replace")
        except OSError:
            continue
        if marker in cmd and int(pid) != os.getpid():
            pids.append(int(pid))
    return pids


def kill_group(p, d):
    """SIGKILL to mpiexec's group and to every rank at once, then wait until all are gone."""
    pids = ranks_of(d)
    try:
        os.killpg(p.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    for pid in pids:
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    p.wait()
    t0 = time.time()
    while ranks_of(d) and time.time() - t0 < 10:
        for pid in ranks_of(d):
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        time.sleep(0.05)


def steps_done(out):
    try:
        with open(os.path.join(out, "steps.csv")) as f:
            return max(0, sum(1 for line in f if line.endswith("\n")) - 1)
    except OSError:
        return 0


def wait_and_pick(out, p, rng, targeted):
    """Wait until the run is 1-6 steps further than it was (a step count drawn from rng), then: targeted, until a
    checkpoint write or a new XDMF step starts (at most 5 s more) plus 0-20 ms; else 0-0.1 s more (inside a step,
    an output or a checkpoint write). Gives up after 300 s. (About 5 steps per attempt at 0.04 s per step: 20
    kills fit in the 200 steps.)"""
    target = steps_done(out) + rng.randint(1, 6)
    t_end = time.time() + 300
    while p.poll() is None and steps_done(out) < target and time.time() < t_end:
        time.sleep(0.005)
    if not targeted:
        time.sleep(rng.uniform(0, 0.1))
        return
    n0 = len(glob.glob(os.path.join(out, "fluid_*.h5")))
    t_end = time.time() + 5
    while p.poll() is None and time.time() < t_end:
        if activity(out) == "checkpoint write" or len(glob.glob(os.path.join(out, "fluid_*.h5"))) != n0:
            time.sleep(rng.uniform(0, 0.02))
            return
        time.sleep(0.001)


def chaos_run(d, rng):
    out = os.path.join(d, "out")
    log = open(os.path.join(d, "log.txt"), "ab")
    kills = []
    for k in range(A.kills + 1):
        extra = ["--force"]
        if checkpoints(out):
            extra = ["--restart", "latest", "--force"]
        log.write(("\n=== attempt %d: %s\n" % (k, " ".join(extra))).encode())
        log.flush()
        p = start(d, extra, log)
        if k == A.kills:
            rc = p.wait()
            if rc != 0:
                fail("the last run (no kill) exited %d; see %s" % (rc, os.path.join(d, "log.txt")))
            break
        wait_and_pick(out, p, rng, targeted=k % 2 == 1)
        what = activity(out)
        if p.poll() is not None:
            if p.returncode != 0:
                fail("attempt %d exited %d before its kill; see %s" % (k, p.returncode, os.path.join(d, "log.txt")))
                return kills
            kills.append((k, "finished before the kill", last_step(out)))
            break
        kill_group(p, d)
        kills.append((k, what, last_step(out)))
        print("chaos: kill %2d during %-22s after step %s" % (k + 1, what, kills[-1][2]), flush=True)
    return kills


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def physics(header, rows):
    keep = [i for i, h in enumerate(header) if not TIMING.search(h)]
    return [[r[i] for i in keep] for r in rows]


def compare_csv(name, ref, got):
    if not os.path.exists(got):
        fail("%s missing" % name)
        return
    hr, rr = read_csv(ref)
    hg, rg = read_csv(got)
    if hr != hg:
        fail("%s: header differs" % name)
        return
    pr, pg = physics(hr, rr), physics(hg, rg)
    if pr != pg:
        n = min(len(pr), len(pg))
        first = next((i for i in range(n) if pr[i] != pg[i]), n)
        fail("%s: %d rows (reference %d), first difference at row %d: %s vs %s" %
             (name, len(pg), len(pr), first + 1, pg[first] if first < len(pg) else "-",
              pr[first] if first < len(pr) else "-"))


def compare_steps(ref, got):
    hg, rg = read_csv(got)
    steps = [int(r[0]) for r in rg]
    if steps != list(range(1, A.steps + 1)):
        dup = sorted({s for s in steps if steps.count(s) > 1})
        gap = sorted(set(range(1, A.steps + 1)) - set(steps))
        fail("steps.csv: steps are not 1..%d once each (duplicates %s, missing %s)" % (A.steps, dup[:10], gap[:10]))
    compare_csv("steps.csv", ref, got)


def h5_items(path):
    items = {}
    with h5py.File(path, "r") as f:
        for k, v in f.attrs.items():
            items["@" + k] = v
        def visit(name, obj):
            if isinstance(obj, h5py.Dataset):
                items[name] = obj[()]
            for k, v in obj.attrs.items():
                items[name + "@" + k] = v
        f.visititems(visit)
    return items


def same(a, b):
    a, b = np.asarray(a), np.asarray(b)
    if a.dtype.kind == "f":
        return a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes()
    return a.shape == b.shape and np.array_equal(a, b)


def compare_checkpoint(ref_out, out):
    cr, cg = checkpoints(ref_out), checkpoints(out)
    if not cg or os.path.basename(cr[-1]) != os.path.basename(cg[-1]):
        fail("final checkpoint: %s vs reference %s" % (cg[-1:] or "none", os.path.basename(cr[-1])))
        return 0
    ir, ig = h5_items(cr[-1]), h5_items(cg[-1])
    if set(ir) != set(ig):
        fail("final checkpoint: items differ: %s" % sorted(set(ir) ^ set(ig))[:10])
        return 0
    bad = [k for k in ir if not same(ir[k], ig[k])]
    if bad:
        fail("final checkpoint %s: %d of %d items differ from the reference, e.g. %s" %
             (os.path.basename(cg[-1]), len(bad), len(ir), bad[:5]))
    return len(ir)


def compare_xdmf(ref_out, out):
    for ref in sorted(glob.glob(os.path.join(ref_out, "*.xdmf"))):
        name = os.path.basename(ref)
        got = os.path.join(out, name)
        if not os.path.exists(got):
            fail("%s missing" % name)
            continue
        (nr, ir), (ng, ig) = xdmf_items(ref), xdmf_items(got)

        def steps_data(items, top):  # the step files' datasets; each restart writes its own mesh file
            return [i.replace(top, "") for i in items if "_mesh" not in os.path.basename(i.split(":")[0])]
        if nr != ng or steps_data(ir, ref_out) != steps_data(ig, out):
            fail("%s: %d steps (reference %d) or other step datasets" % (name, ng, nr))
        r = subprocess.run([A.h5_readback] + ig, capture_output=True, text=True)
        if r.returncode != 0:
            fail("%s: h5_readback: %s" % (name, (r.stdout + r.stderr).strip()[-300:]))


def check_outputs(ref, d):
    ref_out, out = os.path.join(ref, "out"), os.path.join(d, "out")
    n = compare_checkpoint(ref_out, out)
    compare_steps(os.path.join(ref_out, "steps.csv"), os.path.join(out, "steps.csv"))
    for name in ["newton.csv"] + [os.path.basename(p) for p in glob.glob(os.path.join(ref_out, "probe_*.csv"))]:
        compare_csv(name, os.path.join(ref_out, name), os.path.join(out, name))
    compare_xdmf(ref_out, out)
    left = [p for p in os.listdir(out) if ".tmp" in p]
    if left:
        fail("temporary files left: %s" % left)
    with open(os.path.join(out, "run.json")) as f:
        if '"completed"' not in f.read():
            fail("run.json does not say completed")
    return n


def main():
    rng = random.Random(A.seed)
    random.seed(A.seed)
    t0 = time.time()
    ref = prepare("ref")
    with open(os.path.join(ref, "log.txt"), "wb") as log:
        rc = start(ref, [], log).wait()
    if rc != 0:
        print("chaos: the reference run failed (exit %d), see %s/log.txt" % (rc, ref))
        return 1
    t_ref = time.time() - t0
    d = prepare("chaos")
    kills = chaos_run(d, rng)
    t_chaos = time.time() - t0 - t_ref
    n = check_outputs(ref, d) if not FAILURES else 0
    done = sum(1 for _, what, _ in kills if what != "finished before the kill")
    if done != A.kills:
        fail("%d interruptions, expected %d (the run finished before the last ones)" % (done, A.kills))
    kinds = {}
    for _, what, _ in kills:
        kinds[what] = kinds.get(what, 0) + 1
    print("chaos: %d ranks, %d steps: reference %.0f s; %d interruption(s) (%s) and the restarts to the end %.0f s; "
          "final checkpoint: %d items compared bit for bit" %
          (A.ranks, A.steps, t_ref, len(kills), ", ".join("%d during %s" % (v, k) for k, v in kinds.items()),
           t_chaos, n))
    if FAILURES:
        print("chaos: %d failure(s)" % len(FAILURES))
        return 1
    print("chaos: pass")
    return 0


if __name__ == "__main__":
    sys.exit(main())
