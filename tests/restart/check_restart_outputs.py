#!/usr/bin/python3
"""A restart checks the outputs it continues (tests/restart.cmake; docs/running.md "Checkpoint and restart").

usage: check_restart_outputs.py LAMINA MODE
  refuse    a tiny tube run of 6 steps (output.every = 2, checkpoint.every = 3, FaCSI: newton.csv), restarted
            from its checkpoint of step 3 after damaging one output at a time: steps.csv, newton.csv or the
            probe missing, or ending before the checkpoint (cut to earlier rows), an XDMF step file missing or
            not HDF5: exit status 2 with a message naming the file, the checkpoint's step and the file's last
            step; nothing is changed by a refusal (the newer checkpoint of step 6 is still there, steps.csv
            keeps its rows)
  continue  the same run restarted from step 3 with torn last lines in the three CSV logs, a missing
            wall.xdmf index and a stale XDMF step file of a later run: exit status 0, every output equal in
            its steps to the uninterrupted run (steps 1..6 once each, newton.csv's (step, iteration) keys, the
            probe's times, 4 XDMF steps per series at the probe times and t = 0, no step file beyond them);
            an empty steps.csv starts anew after the checkpoint (a warning, rows 4..6)
  sigkill   a 2-rank run of 80 steps SIGKILLed three times at moments spread over the run and restarted with
            --restart latest until it completes: the outputs are those of one run (no gap, no duplicate, XDMF
            steps = probe times + t = 0, step files = index entries)
Each mode uses its own directory in the working directory."""
import csv
import os
import random
import re
import shutil
import signal
import subprocess
import sys
import time

LAMINA, MODE = sys.argv[1], sys.argv[2]
DT = 5e-4
TINY = """[mesh]
n_circ = 8
n_axial = 2
n_radial_lumen = 1
n_radial_layer = 1
[time]
dt = 5e-4
end = 3e-3
[output]
every = 2
log_level = warn
[checkpoint]
every = 3
"""
fails = []


def expect(cond, msg):
    if not cond:
        fails.append(msg)
        print("FAIL:", msg)
    return cond


def run(d, extra=(), restart=None, ranks=1, timeout=300):
    cmd = (["mpiexec", "--oversubscribe", "-n", str(ranks)] if ranks > 1 else []) + \
          [LAMINA, "run", os.path.join(os.path.dirname(d), "tiny.ini"), "-s", "output.directory=" + d] + list(extra)
    if restart:
        cmd += ["--restart", restart]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)


def rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def xdmf_times(d, name):
    text = open(os.path.join(d, name + ".xdmf")).read()
    return [float(t) for t in re.findall(r'<Time Value="([^"]+)"', text)]


def step_files(d, name):
    return sorted(f for f in os.listdir(d) if re.fullmatch(name + r"_\d{6}\.h5", f))


def base(top):
    shutil.rmtree(top, ignore_errors=True)
    os.makedirs(top)
    with open(os.path.join(top, "tiny.ini"), "w") as f:
        f.write(TINY)
    ref = os.path.join(top, "ref")
    p = run(ref)
    expect(p.returncode == 0, "the uninterrupted run failed (%d): %s" % (p.returncode, p.stderr[-800:]))
    return ref


def copy(top, ref, name):
    d = os.path.join(top, name)
    shutil.rmtree(d, ignore_errors=True)
    shutil.copytree(ref, d)
    return d


def cut_csv(path, keep):
    """Keep the header and the rows whose first value satisfies keep(value)."""
    lines = open(path).read().splitlines(True)
    with open(path, "w") as f:
        f.write(lines[0])
        f.writelines(l for l in lines[1:] if keep(float(l.split(",")[0])))


def mode_refuse():
    top = "rsout_refuse"
    ref = base(top)
    if fails:
        return
    ck3 = "checkpoint_00000003.h5"
    cases = [
        ("steps_missing", lambda d: os.remove(os.path.join(d, "steps.csv")), r"'[^']*steps\.csv' is missing"),
        ("newton_missing", lambda d: os.remove(os.path.join(d, "newton.csv")), r"'[^']*newton\.csv' is missing"),
        ("probe_missing", lambda d: os.remove(os.path.join(d, "probe_theta0.csv")),
         r"'[^']*probe_theta0\.csv' is missing"),
        ("steps_short", lambda d: cut_csv(os.path.join(d, "steps.csv"), lambda s: s <= 2),
         r"steps\.csv' ends at step 2, before the checkpoint's step 3"),
        ("newton_short", lambda d: cut_csv(os.path.join(d, "newton.csv"), lambda s: s <= 1),
         r"newton\.csv' ends at step 1, before the checkpoint's step 3"),
        ("probe_short", lambda d: cut_csv(os.path.join(d, "probe_theta0.csv"), lambda t: False),
         r"probe_theta0\.csv' has no row, while the checkpoint's run wrote rows up to t = 0\.001"),
        ("xdmf_step_missing", lambda d: os.remove(os.path.join(d, "fluid_000001.h5")),
         r"fluid_000001\.h5' \(XDMF step 1 of the 2 steps the checkpoint's run wrote\) cannot be read: No such file"),
        ("xdmf_step_not_hdf5", lambda d: open(os.path.join(d, "wall_000001.h5"), "w").write("torn"),
         r"wall_000001\.h5' \(XDMF step 1 of the 2 steps .*not a readable HDF5 file"),
    ]
    for name, damage, pattern in cases:
        d = copy(top, ref, name)
        damage(d)
        before = open(os.path.join(d, "steps.csv")).read() if os.path.exists(os.path.join(d, "steps.csv")) else None
        t0 = time.time()
        p = run(d, restart=os.path.join(d, ck3))
        secs = time.time() - t0
        msg = next((l for l in p.stderr.splitlines() if l.startswith("lamina: error:")), "")
        expect(p.returncode == 2, "%s: exit status %d, expected 2: %s" % (name, p.returncode, p.stderr[-600:]))
        expect(re.search(pattern, msg), "%s: message does not match /%s/: %s" % (name, pattern, msg))
        expect("step 3" in msg and ck3 in msg, "%s: the message does not name the checkpoint and its step: %s" % (name, msg))
        expect(os.path.exists(os.path.join(d, "checkpoint_00000006.h5")),
               "%s: the refused restart removed the newer checkpoint" % name)
        if before is not None:
            expect(open(os.path.join(d, "steps.csv")).read() == before, "%s: the refused restart changed steps.csv" % name)
        print("%-20s exit %d in %.1f s: %s" % (name, p.returncode, secs, msg[:160]))


def same_outputs(d, ref, what):
    s, sr = rows(os.path.join(d, "steps.csv")), rows(os.path.join(ref, "steps.csv"))
    steps = [int(r["step"]) for r in s]
    expect(steps == [int(r["step"]) for r in sr], "%s: steps.csv steps %s" % (what, steps))
    nk = [(r["step"], r["newton_iteration"], r["attempt"]) for r in rows(os.path.join(d, "newton.csv"))]
    nkr = [(r["step"], r["newton_iteration"], r["attempt"]) for r in rows(os.path.join(ref, "newton.csv"))]
    expect(len(nk) == len(set(nk)), "%s: duplicate newton.csv rows" % what)
    expect(sorted(set(k[0] for k in nk), key=int) == sorted(set(k[0] for k in nkr), key=int),
           "%s: newton.csv steps %s vs %s" % (what, sorted(set(k[0] for k in nk)), sorted(set(k[0] for k in nkr))))
    pt = [float(r["time"]) for r in rows(os.path.join(d, "probe_theta0.csv"))]
    ptr = [float(r["time"]) for r in rows(os.path.join(ref, "probe_theta0.csv"))]
    expect(pt == ptr, "%s: probe times %s vs %s" % (what, sorted(set(pt)), sorted(set(ptr))))
    for name in ("fluid", "wall", "interface"):
        xt = xdmf_times(d, name)
        expect(xt == xdmf_times(ref, name), "%s: %s.xdmf times %s vs %s" % (what, name, xt, xdmf_times(ref, name)))
        expect(xt == [0.0] + sorted(set(pt)), "%s: %s.xdmf times %s, probe times %s" % (what, name, xt, sorted(set(pt))))
        expect(len(step_files(d, name)) == len(xt), "%s: %d %s step files for %d steps" % (what, len(step_files(d, name)),
                                                                                         name, len(xt)))


def mode_continue():
    top = "rsout_continue"
    ref = base(top)
    if fails:
        return
    d = copy(top, ref, "torn")
    for f, tail in (("steps.csv", "7,0.0035,3,2"), ("newton.csv", "7,0,12"), ("probe_theta0.csv", "0.0035,0.1")):
        with open(os.path.join(d, f), "a") as fp:
            fp.write(tail)  # a torn row without newline: what a SIGKILL in the middle of a row leaves
    os.remove(os.path.join(d, "wall.xdmf"))
    shutil.copy(os.path.join(d, "fluid_000003.h5"), os.path.join(d, "fluid_000007.h5"))  # of a later, replaced run
    p = run(d, ["-s", "output.log_level=info"], restart=os.path.join(d, "checkpoint_00000003.h5"))
    expect(p.returncode == 0, "torn: exit status %d: %s" % (p.returncode, p.stderr[-800:]))
    log = p.stdout + p.stderr
    expect("torn last line is dropped" in log, "torn: no line about the torn rows")
    expect(re.search(r"wall\.xdmf' is missing; rebuilt from its step files 0\.\.1", log), "torn: no index rebuild line")
    expect(re.search(r"removed [1-9]\d* XDMF step file", log), "torn: no line about the removed step files")
    expect(not os.path.exists(os.path.join(d, "fluid_000007.h5")), "torn: the stale fluid_000007.h5 is still there")
    if p.returncode == 0:
        same_outputs(d, ref, "torn")
        print("torn rows, missing index, stale step file: continued, outputs as the uninterrupted run's")
    d = copy(top, ref, "empty")
    open(os.path.join(d, "steps.csv"), "w").close()
    p = run(d, restart=os.path.join(d, "checkpoint_00000003.h5"))
    expect(p.returncode == 0, "empty: exit status %d: %s" % (p.returncode, p.stderr[-800:]))
    expect("steps.csv' is empty: it starts anew after step 3" in p.stderr, "empty: no warning: " + p.stderr[-400:])
    if p.returncode == 0:
        steps = [int(r["step"]) for r in rows(os.path.join(d, "steps.csv"))]
        expect(steps == [4, 5, 6], "empty: steps.csv steps %s, expected 4..6" % steps)
        print("empty steps.csv: continued after step 3 with a warning, rows %s" % steps)


def kill_run(p, d):
    os.killpg(p.pid, signal.SIGKILL)
    p.communicate()
    t0 = time.time()
    while time.time() - t0 < 10:  # the ranks (Open MPI puts them in process groups of their own)
        left = []
        for pid in filter(str.isdigit, os.listdir("/proc")):
            try:
                cmd = open("/proc/%s/cmdline" % pid, "rb").read().decode(errors="replace")
            except OSError:
                continue
            if d in cmd and int(pid) != os.getpid() and "check_restart_outputs" not in cmd:
                left.append(int(pid))
        if not left:
            return
        for pid in left:
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        time.sleep(0.1)


def mode_sigkill():
    top = "rsout_sigkill"
    shutil.rmtree(top, ignore_errors=True)
    os.makedirs(top)
    with open(os.path.join(top, "tiny.ini"), "w") as f:
        f.write(TINY.replace("end = 3e-3", "end = 0.04"))  # 80 steps: three kills fit even at 0.04 s per step
    d = os.path.join(top, "out")
    nsteps, kills, restarts = 80, 0, 0
    rnd = random.Random(21)
    t_start = time.time()
    while time.time() - t_start < 600:
        cmd = ["mpiexec", "--oversubscribe", "-n", "2", LAMINA, "run", os.path.join(top, "tiny.ini"),
               "-s", "output.directory=" + d]
        if os.path.isdir(d) and any(re.fullmatch(r"checkpoint_\d{8}\.h5", f) for f in os.listdir(d)):
            cmd += ["--restart", "latest"]
            restarts += 1
        if kills:
            cmd += ["--force"]  # the killed run's lock is stale (docs/running.md "Output-directory lock")
        p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True)
        if kills < 3:
            target = rnd.randint(4, 12) + 12 * kills  # a step count to kill at, spread over the run
            while p.poll() is None:
                try:
                    n = sum(1 for _ in open(os.path.join(d, "steps.csv"))) - 1
                except OSError:
                    n = 0
                if n >= target:
                    time.sleep(rnd.random() * 0.3)  # inside a step, an output or a checkpoint write
                    break
                time.sleep(0.02)
            if p.poll() is None:
                kill_run(p, d)
                kills += 1
                continue
        out, err = p.communicate()
        expect(p.returncode == 0, "sigkill: run exit status %d: %s" % (p.returncode, err.decode()[-800:]))
        break
    print("sigkill: %d kills, %d restarts, %.1f s" % (kills, restarts, time.time() - t_start))
    expect(kills == 3, "sigkill: %d kills, expected 3 (the run ended early?)" % kills)
    steps = [int(r["step"]) for r in rows(os.path.join(d, "steps.csv"))]
    expect(steps == list(range(1, nsteps + 1)), "sigkill: steps.csv steps %s" % steps)
    nk = [(r["step"], r["newton_iteration"], r["attempt"]) for r in rows(os.path.join(d, "newton.csv"))]
    expect(len(nk) == len(set(nk)), "sigkill: duplicate newton.csv rows")
    expect(sorted(set(int(k[0]) for k in nk)) == list(range(1, nsteps + 1)), "sigkill: newton.csv steps")
    pt = sorted(set(float(r["time"]) for r in rows(os.path.join(d, "probe_theta0.csv"))))
    want = [k * DT for k in range(2, nsteps + 1, 2)]
    expect(len(pt) == len(want) and all(abs(a - b) < 1e-12 for a, b in zip(pt, want)), "sigkill: probe times %s" % pt)
    for name in ("fluid", "wall", "interface"):
        xt = xdmf_times(d, name)
        expect(len(xt) == len(want) + 1 and all(abs(a - b) < 1e-12 for a, b in zip(xt, [0.0] + want)),
               "sigkill: %s.xdmf times %s" % (name, xt))
        expect(len(step_files(d, name)) == len(xt), "sigkill: %d %s step files for %d steps" %
               (len(step_files(d, name)), name, len(xt)))
    print("sigkill: %d steps once each, %d probe times = XDMF steps - 1" % (len(steps), len(pt)))


{"refuse": mode_refuse, "continue": mode_continue, "sigkill": mode_sigkill}[MODE]()
if fails:
    print("FAIL:\n  " + "\n  ".join(fails))
    sys.exit(1)
print("passed")
