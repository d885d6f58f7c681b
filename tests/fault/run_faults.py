#!/usr/bin/python3
"""Fault injection through `lamina run` (docs/running.md "Input limits", "Exit status", "Memory check").

usage: run_faults.py LAMINA H5_READBACK SOURCE_DIR WORK_DIR [CASE-REGEX]

Every case of CASES runs `lamina run` (under mpiexec for 2 ranks) in WORK_DIR/<case>/ on a hostile input
and asserts
  - the exit status (mpiexec's: non-zero if any rank failed),
  - that rank 0's stderr matches the case's regex (the message names the cause: file, line, key, value),
  - that the run ends within the case's limit (no rank hangs: the process group is killed at the limit
    and the case fails).
The case `sigkill_hdf5` kills a 2-rank run with SIGKILL once it has written XDMF steps, then checks that
every step listed in each .xdmf reads back (H5_READBACK, tests/fault/h5_readback.c) and that steps.csv
and newton.csv parse. WORK_DIR/faults.md gets a Markdown table of every case (bench/results/faults.md is
one such table). Exit status 0 if every case passed.
"""
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
import xml.etree.ElementTree as ET

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from xdmf_items import xdmf_items  # noqa: E402

LAMINA, H5_READBACK, SRC, WORK = (os.path.abspath(a) for a in sys.argv[1:5])
ONLY = re.compile(sys.argv[5]) if len(sys.argv) > 5 else None
SMALL_MSH = os.path.join(SRC, "tests", "mesh", "small_ok.msh")
WAVEFORM = "time,pressure\n0,0\n0.001,1000\n0.002,0\n"

# The smallest tube that runs (2 axial cells, direct solver): about 2-5 s per step on a loaded machine.
TINY = """[mesh]
n_circ = 8
n_axial = 2
n_radial_lumen = 1
n_radial_layer = 1
[time]
dt = 5e-4
end = 5e-4
[solver]
type = direct
[output]
directory = out
"""


def msh_variant(old, new):
    text = open(SMALL_MSH).read()
    assert old in text, old
    return text.replace(old, new, 1)


def gmsh_ini(file):
    return "[mesh]\ntype = gmsh\nfile = %s\n" % file


# 3 steps with a checkpoint after each (the I/O error cases of issue 21)
IO_ARGS = ["-s", "time.end=0.0015", "-s", "checkpoint.every=1", "-s", "checkpoint.keep=0"]


def gmsh_cylinder(path):
    """The Gmsh short tube: tests/mesh/cylinder.geo meshed into path (a `files` entry that is a function)."""
    geo = os.path.join(SRC, "tests", "mesh", "cylinder.geo")
    subprocess.run(["gmsh", "-3", "-format", "msh41", geo, "-o", path], check=True, stdout=subprocess.DEVNULL,
                   stderr=subprocess.STDOUT)


# name, ranks, data file (str/bytes, None = none written), extra arguments (with {dir} = the case's
# directory; the data file is {dir}/case.ini), set-up (files to create: name -> str/bytes/"FIFO"/
# ("SPARSE", size)), environment, expected exit status, regex on rank 0's stderr, limit in seconds.
def C(name, ranks, ini, args=(), files=None, env=None, status=2, regex="", limit=30, data="case.ini"):
    return dict(name=name, ranks=ranks, ini=ini, args=list(args), files=files or {}, env=env or {}, status=status,
                regex=regex, limit=limit, data=data)


# --- restart outputs (issue 21): the set-up of the cases of that block ---
def restart_setup(damage):
    """A first run of the tiny tube (3 steps, a checkpoint after each, XDMF every step) in {dir}/out, then
    damage(out) to one of its outputs; the case restarts it with --restart latest."""
    def setup(d):
        out = os.path.join(d, "out")
        subprocess.run([LAMINA, "run", os.path.join(d, "case.ini"), "-s", "output.directory=" + out, "-s",
                        "time.end=1.5e-3", "-s", "checkpoint.every=1", "-s", "checkpoint.keep=0"], cwd=d,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=120, check=True)
        damage(out)
    return setup


def cut_rows(path, last):
    lines = open(path).read().splitlines(True)
    open(path, "w").writelines(lines[:1] + [l for l in lines[1:] if float(l.split(",")[0]) <= last])


def P(name, ranks, proc, status=2, limit=60):
    """A case run by the function named proc (a custom procedure: several processes, signals, set-up)."""
    return dict(C(name, ranks, None, status=status, limit=limit), proc=proc)


CASES = [
    # --- the data file ---
    C("data_dev_zero", 1, None, data="/dev/zero",
      regex=r"the data file '/dev/zero' is a character device.*allowed: a regular file"),
    C("data_directory", 2, None, data="{dir}", regex=r"the data file '.*' is a directory; allowed: a regular file"),
    C("data_fifo", 1, None, data="{dir}/fifo.ini", files={"fifo.ini": "FIFO"},
      regex=r"fifo\.ini' is a FIFO \(named pipe\); allowed: a regular file"),
    C("data_too_big", 1, None, data="{dir}/big.ini", files={"big.ini": ("SPARSE", (16 << 20) + 1)},
      regex=r"big\.ini' has 16777217 bytes .*allowed: at most 16777216 bytes \(16\.0 MiB\) for a data file"),
    C("data_nul_in_value", 1, b"[time]\ndt = 0.001\nend = 0.0\x001\n",
      regex=r"case\.ini:3: the data file contains a NUL byte"),
    C("data_nul_in_value_2ranks", 2, b"[time]\ndt = 0.001\nend = 0.0\x001\n",
      regex=r"case\.ini:3: the data file contains a NUL byte"),
    C("data_missing", 1, None, data="{dir}/nosuch.ini",
      regex=r"cannot open the data file '.*nosuch\.ini': No such file or directory"),
    C("data_empty_warns", 1, "", args=["-s", "mesh.n_circ=8", "-s", "mesh.n_axial=2", "-s", "mesh.n_radial_lumen=1",
                                       "-s", "mesh.n_radial_layer=1", "-s", "solver.type=direct",
                                       "-s", "time.end=0.001", "-s", "output.directory={dir}/out"],
      status=0, regex=r"warning: data file '.*case\.ini' sets no key \(empty, or comments only\)", limit=120),
    C("unknown_key", 1, "[fluid]\ndensity = 1\nviscosty = 0.04\n",
      regex=r"case\.ini:3: \[fluid\] viscosty = 0\.04: unknown key.*allowed: density, viscosity"),
    C("bad_value", 2, "[fluid]\ndensity = -1\n", regex=r"case\.ini:2: \[fluid\] density = -1.*must be > 0"),
    C("bad_override", 1, TINY, args=["-s", "mesh.n_axial=ten"], regex=r"-s mesh\.n_axial=ten.*not an integer"),
    C("data_long_line", 1, "[output]\ndirectory = " + "a" * 300 + "\n", regex=r"case\.ini:2: line longer than"),
    C("output_dir_is_file_2ranks", 2, TINY, args=["-s", "output.directory={dir}/case.ini"],
      regex=r"cannot create directory '.*case\.ini': '.*case\.ini' exists and is not a directory"),
    # --- output-directory lock and smaller items (issue 21) ---
    # docs/running.md "Output-directory lock": a second run in a directory is refused naming the first, a
    # stale lock (SIGKILL) is refused without --force and taken with it (removing the dead PID's tmp files);
    # a symbolic-link loop and a too long output.directory are input errors; a second SIGTERM exits 4.
    P("lock_concurrent", 1, "lock_concurrent", limit=240),
    P("lock_concurrent_2ranks", 2, "lock_concurrent", limit=240),
    P("lock_stale_sigkill", 1, "lock_stale_sigkill", limit=240),
    P("output_dir_symlink_loop", 1, "lock_symlink_loop"),
    C("output_dir_too_long", 1, TINY, args=["-s", "output.directory={dir}/" + "a" * 4000],
      regex=r"\[output\] directory = '.*' is 40\d\d bytes long \(path too long\); allowed: 1 to 4000 bytes"),
    C("output_dir_name_too_long_2ranks", 2, TINY, args=["-s", "output.directory={dir}/" + "b" * 300],
      regex=r"cannot create directory '.*bbbb': path too long \(File name too long\); allowed: components of at "
            r"most 255 bytes"),
    P("second_sigterm", 1, "lock_second_sigterm", status=4, limit=120),
    P("second_sigterm_2ranks", 2, "lock_second_sigterm", status=4, limit=120),
    # --- time steps ---
    C("dt_1e-12", 1, TINY, args=["-s", "time.dt=1e-12"],
      regex=r"\[time\] end = 0\.0005 with \[time\] dt = 1e-12 gives 5e\+08 time steps; allowed: at most 100000000 "
            r"steps"),
    C("dt_1e-12_2ranks", 2, TINY, args=["-s", "time.dt=1e-12", "-s", "time.end=0.01"],
      regex=r"\[time\] end = 0\.01 with \[time\] dt = 1e-12 gives 1e\+10 time steps"),
    C("end_1e300", 1, TINY, args=["-s", "time.end=1e300"],
      regex=r"\[time\] end = 1e\+300 with \[time\] dt = 0\.0005 gives 2e\+303 time steps"),
    C("dt_1e-310", 1, TINY, args=["-s", "time.dt=1e-310"],
      regex=r"\[time\] dt = 1e-310 is not a normal positive number"),
    # --- memory ---
    C("refinement_64", 1, TINY, args=["-s", "mesh.refinement=64"],
      regex=r"memory check: \[mesh\] tube with refinement = 64 .* GiB .*physical memory; allowed: a coarser tube "
            r"\(lower mesh\.refinement"),
    C("memory_fake_limit_2ranks", 2, TINY, env={"LAMINA_PHYS_MEMORY": "1000000"},
      regex=r"memory check: .*0\.000931 GiB of physical memory.*mesh\.memory_check = false"),
    C("memory_check_off", 1, TINY, args=["-s", "mesh.memory_check=false"], env={"LAMINA_PHYS_MEMORY": "1000000"},
      status=0, regex=r"^(?!.*memory check)", limit=120),
    C("gmsh_memory_fake_limit", 1, gmsh_ini("small.msh"), files={"small.msh": open(SMALL_MSH).read()},
      env={"LAMINA_PHYS_MEMORY": "100000"},
      regex=r"small\.msh: line 43: \$Nodes and \$Elements header counts: memory check: 6 nodes, 9 elements"),
    # --- Gmsh files ---
    C("gmsh_elements_plus_one", 1, gmsh_ini("m.msh"), files={"m.msh": msh_variant("8 9 1 9\n", "8 10 1 9\n")},
      regex=r"m\.msh:61: \$Elements announces 10 elements \(line 43\) but its 8 blocks hold 9"),
    C("gmsh_elements_plus_one_2ranks", 2, gmsh_ini("m.msh"),
      files={"m.msh": msh_variant("8 9 1 9\n", "8 10 1 9\n")}, regex=r"\$Elements announces 10 elements"),
    C("gmsh_nodes_4e9", 1, gmsh_ini("m.msh"), files={"m.msh": msh_variant("2 6 10 99\n", "2 4000000000 10 99\n")},
      regex=r"m\.msh:26: number of nodes = 4000000000; allowed: at most 2\^31"),
    C("gmsh_nodes_too_many", 1, gmsh_ini("m.msh"), files={"m.msh": msh_variant("2 6 10 99\n", "2 600 10 99\n")},
      regex=r"m\.msh:26: number of nodes = 600, but the rest of the file \(\d+ bytes\) holds at most"),
    C("gmsh_refinement_2ranks", 2, gmsh_ini("small.msh"), files={"small.msh": open(SMALL_MSH).read()},
      args=["-s", "mesh.refinement=7"],
      regex=r"\[mesh\] refinement = 7: refinement applies to the generated tube, not to the Gmsh mesh .*small\.msh"),
    # every other generator key is refused where the mesh type does not read it (docs/mesh.md "Keys of each mesh type")
    C("gmsh_tube_key_2ranks", 2, gmsh_ini("small.msh"), files={"small.msh": open(SMALL_MSH).read()},
      args=["-s", "mesh.n_circ=24"],
      regex=r"\[mesh\] n_circ = 24: n_circ applies to the generated tube, not to the Gmsh mesh '.*small\.msh' "
            r"\(mesh\.type = gmsh\), and would be ignored; allowed: leave it out \(default 16\)"),
    C("tube_plaque_key", 1, TINY, args=["-s", "mesh.plaque_angle=180"],
      regex=r"\[mesh\] plaque_angle = 180: plaque_angle applies to mesh\.type = stenosis or stented, not to "
            r"mesh\.type = tube"),
    C("gmsh_name_with_space", 1, gmsh_ini("m.msh"), files={"m.msh": msh_variant('"wall"', '"arterial wall"')},
      regex=r'm\.msh:\d+: physical group "arterial wall" \(dimension 3, tag \d+\): character \' \' cannot be used in '
            r'\[region NAME\] / \[boundary NAME\]; rename the physical group in the \.geo, e.g\. to "arterial_wall"'),
    C("gmsh_directory", 1, gmsh_ini("."), regex=r"the mesh file '.*' is a directory; allowed: a regular file"),
    C("gmsh_dev_zero", 1, gmsh_ini("/dev/zero"), regex=r"the mesh file '/dev/zero' is a character device"),
    C("gmsh_fifo", 1, gmsh_ini("fifo.msh"), files={"fifo.msh": "FIFO"},
      regex=r"the mesh file '.*fifo\.msh' is a FIFO \(named pipe\); allowed: a regular file"),
    C("gmsh_missing", 2, gmsh_ini("nosuch.msh"),
      regex=r"cannot open the mesh file '.*nosuch\.msh': No such file or directory"),
    C("gmsh_syntax", 1, gmsh_ini(os.path.join(SRC, "tests", "mesh", "bad_nonnumeric.msh")),
      regex=r"bad_nonnumeric\.msh:38: node coordinate: expected a number, found 'x1'"),
    # --- restart outputs (issue 21) ---
    # a restart checks the outputs it continues against the checkpoint (docs/running.md "Checkpoint and restart")
    dict(C("restart_steps_missing_2ranks", 2, TINY, args=["--restart", "latest", "-s", "time.end=2e-3"],
           regex=r"restart from '.*checkpoint_00000003\.h5' \(step 3, t = 0\.0015 s\): '.*steps\.csv' is missing, so "
                 r"the outputs would disagree", limit=60),
         setup=restart_setup(lambda out: os.remove(os.path.join(out, "steps.csv")))),
    dict(C("restart_steps_short", 1, TINY, args=["--restart", "latest", "-s", "time.end=2e-3"],
           regex=r"steps\.csv' ends at step 1, before the checkpoint's step 3.*--restart .*checkpoint_00000001\.h5",
           limit=60),
         setup=restart_setup(lambda out: cut_rows(os.path.join(out, "steps.csv"), 1))),
    dict(C("restart_xdmf_step_missing_2ranks", 2, TINY, args=["--restart", "latest", "-s", "time.end=2e-3"],
           regex=r"'.*wall_000002\.h5' \(XDMF step 2 of the 4 steps the checkpoint's run wrote\) cannot be read",
           limit=60),
         setup=restart_setup(lambda out: os.remove(os.path.join(out, "wall_000002.h5")))),
    # --- failure diagnosis (issue 21) ---
    # the Gmsh short tube (tests/mesh/cylinder.geo, tests/robust/cylinder.ini: data/tube.ini physics) without the stabilisation of its open
    # sections (backflow_gradient = 0 on both) fails at step 9 or 10; without retries (time.max_cuts = 0,
    # solver.retry_rebuild = false, about a minute on 2 ranks) the message names the inflow boundary and the
    # backflow keys, not the generic hint of the failure kind (docs/running.md "Failure diagnosis")
    *([C("diag_gmsh_inflow_2ranks", 2, None, data=os.path.join(SRC, "tests", "robust", "cylinder.ini"),
         args=["-s", "mesh.file={dir}/cylinder.msh",
               "-s", "boundary.inlet.backflow_gradient=0", "-s", "boundary.outlet.backflow_gradient=0",
               "-s", "time.max_cuts=0", "-s", "solver.retry_rebuild=false", "-s", "output.every=1000"],
         files={"cylinder.msh": gmsh_cylinder}, status=1, limit=600,
         regex=r"\A(?!.*check the materials).*lamina: error: step \d+ \(t = [0-9.e-]+ s\) failed after 1 attempt\(s\).*"
               r"inflow through \[boundary inlet\]: .*raise "
               r"\[boundary inlet\] backflow_gradient \(now 0, default 0\.01\) or set \[boundary inlet\] backflow = 1")]
      if shutil.which("gmsh") else []),
    # --- boundaries and waveforms ---
    C("unknown_boundary", 1, TINY + "[boundary nosuch]\npressure = 0\n",
      regex=r"\[boundary nosuch\].*the mesh has no boundary group 'nosuch'"),
    # flow-rate sections (fsi/profile.h, docs/registry.md "Flow-rate sections"): on a solid face group, a
    # parabolic profile on a non-circular section (the small Gmsh mesh's two-triangle inlet), csv without file
    C("flow_rate_on_solid", 1, TINY + "[boundary outer_wall]\ncondition = flow_rate\n",
      regex=r"\[boundary outer_wall\].*condition = flow_rate is a fluid-face condition but 'outer_wall' is a group "
            r"of solid faces; allowed on solid faces: clamped, free, robin"),
    C("flow_rate_parabolic_not_circular_2ranks", 2,
      gmsh_ini(SMALL_MSH) + "[boundary inlet]\ncondition = flow_rate\nprofile = parabolic\nflow = 1\n",
      regex=r"\[boundary inlet\] profile = parabolic needs a circular section.*allowed: profile = poisson"),
    C("flow_rate_csv_without_file", 1, TINY + "[boundary inlet]\ncondition = flow_rate\nwaveform = csv\n",
      regex=r"face group 'inlet': waveform = csv but no file is given; allowed: file = <csv with columns time,flow"),
    C("flow_rate_csv_nan", 1, TINY + "[boundary inlet]\ncondition = flow_rate\nwaveform = csv\nfile = q.csv\n",
      files={"q.csv": "time,flow\n0,0\n0.001,2\n0.002,nan\n"},
      regex=r"q\.csv:4:7: flow = nan; allowed: a finite number with \|flow\| <= 1e9 cm\^3/s"),
    C("flow_rate_pressure_key", 1, TINY + "[boundary inlet]\ncondition = flow_rate\npressure = 100\n",
      regex=r"\[boundary inlet\].*pressure does not apply to condition = flow_rate.*allowed: pressure only with "
            r"condition normal_stress, total_pressure or coronary"),
    # non-finite and out-of-range values of a CSV waveform: refused at file:line:column (exit 2)
    C("csv_nan", 1, TINY + "[inlet]\ntype = csv\nfile = w.csv\n", files={"w.csv": WAVEFORM + "0.003,nan\n"},
      regex=r"w\.csv:5:7: pressure = nan; allowed: a finite number with \|pressure\| <= 1e9"),
    C("csv_inf_2ranks", 2, TINY + "[inlet]\ntype = csv\nfile = w.csv\n", files={"w.csv": WAVEFORM + "0.003, inf\n"},
      regex=r"w\.csv:5:8: pressure = inf"),
    C("csv_1e308", 1, TINY + "[inlet]\ntype = csv\nfile = w.csv\n", files={"w.csv": WAVEFORM + "0.003,1e308\n"},
      regex=r"w\.csv:5:7: pressure = 1e\+308; allowed"),
    # units in the CSV header (docs/waveforms.md "Units"): an unknown one is refused at file:1:column
    C("csv_unknown_unit", 1, TINY + "[inlet]\ntype = csv\nfile = w.csv\n",
      files={"w.csv": WAVEFORM.replace("time,pressure", "time,pressure[psi]")},
      regex=r"w\.csv:1:15: unknown unit 'psi' of the pressure column; allowed: \[dyne/cm\^2\], \[Pa\], \[kPa\], "
            r"\[mmHg\], or no unit \(dyne/cm\^2\)"),
    C("flow_rate_csv_unknown_unit", 1, TINY + "[boundary inlet]\ncondition = flow_rate\nwaveform = csv\nfile = q.csv\n",
      files={"q.csv": "time,flow[ml/h]\n0,0\n0.001,2\n"},
      regex=r"q\.csv:1:11: unknown unit 'ml/h' of the flow column; allowed: \[cm\^3/s\], \[ml/s\], \[ml/min\], \[l/min\]"),
    # reference_pressure (docs/registry.md "Reference pressure"): no load on a flow-rate section
    C("flow_rate_reference_pressure", 1, TINY + "[boundary inlet]\ncondition = flow_rate\nreference_pressure = 100\n",
      regex=r"\[boundary inlet\].*reference_pressure does not apply to condition = flow_rate.*allowed: "
            r"reference_pressure only with condition normal_stress, total_pressure, resistance, rcr or coronary"),
    C("csv_first_time_nan", 1, TINY + "[inlet]\ntype = csv\nfile = w.csv\n", files={"w.csv": "nan,0\n0.001,1\n0.002,0\n"},
      regex=r"w\.csv:1:1: time = nan; allowed: a finite number"),
    C("csv_missing", 1, TINY + "[inlet]\ntype = csv\nfile = nosuch.csv\n",
      regex=r"\[inlet\] file = .*nosuch\.csv: cannot open the waveform file '.*nosuch\.csv': No such file or "
            r"directory"),
    C("csv_missing_2ranks", 2, TINY + "[inlet]\ntype = csv\nfile = nosuch.csv\n",
      regex=r"\[inlet\] file = .*: cannot open the waveform file .*No such file or directory"),
    C("csv_nul", 1, TINY + "[inlet]\ntype = csv\nfile = w.csv\n", files={"w.csv": WAVEFORM.encode() + b"0.003\x00,1\n"},
      regex=r"w\.csv:5: the waveform file contains a NUL byte"),
    C("csv_too_big", 1, TINY + "[inlet]\ntype = csv\nfile = big.csv\n", files={"big.csv": ("SPARSE", (256 << 20) + 1)},
      regex=r"big\.csv' has 268435457 bytes .*allowed: at most 268435456 bytes \(256\.0 MiB\) for a waveform file"),
    C("csv_dev_zero", 1, TINY + "[inlet]\ntype = csv\nfile = /dev/zero\n",
      regex=r"\[inlet\] file = /dev/zero: the waveform file '/dev/zero' is a character device"),
    # --- 0D outlets (docs/registry.md "0D outlets") ---
    C("rcr_without_c_2ranks", 2, TINY + "[boundary outlet]\ncondition = rcr\nrd = 1000\n",
      regex=r"\[boundary outlet\] \(.*case\.ini:\d+\): condition = rcr needs c; allowed: c > 0 .*required: c, rd"),
    C("resistance_negative", 1, TINY + "[boundary outlet]\ncondition = resistance\nr = -5\n",
      regex=r"case\.ini:\d+: \[boundary outlet\] r = -5.*must be >= 0"),
    C("coronary_pim_missing", 1, TINY + "[boundary outlet]\ncondition = coronary\nram = 1e3\nrv = 1e3\nca = 1e-5\n"
      "cim = 1e-5\nwaveform = csv\nfile = nosuch_pim.csv\n",
      regex=r"face group 'outlet': .*nosuch_pim\.csv.*cannot open the waveform file"),
    C("rcr_with_pressure", 1, TINY + "[boundary outlet]\ncondition = rcr\nc = 1e-4\nrd = 1e3\npressure = 5\n",
      regex=r"pressure does not apply to condition = rcr; allowed: pressure only with condition normal_stress, "
            r"total_pressure or coronary"),
    # --- I/O errors and a full disk (issue 21) ---
    # LAMINA_FAULT_IO=KIND:N[:RANK] (docs/running.md "I/O errors") fails the N-th write of KIND with ENOSPC:
    # 3 steps, a checkpoint after each; the failure comes after checkpoint 1 is complete. Every case: exit 1,
    # the file and the errno text named, run.json "failed", no temporary or unlisted step file left, and the
    # earlier checkpoint restarts (io_failure_post). run_full_disk: the real 3 MB tmpfs.
    dict(C("io_xdmf_step", 1, TINY, args=IO_ARGS, env={"LAMINA_FAULT_IO": "xdmf:30"}, status=1, limit=60,
           regex=r"lamina: error: cannot write dataset '\w+' in '.*/wall_000002\.h5': No space left on device"),
         post="io_failure_post"),
    dict(C("io_xdmf_step_2ranks", 2, TINY, args=IO_ARGS, env={"LAMINA_FAULT_IO": "xdmf:30"}, status=1, limit=60,
           regex=r"lamina: error: cannot write dataset '\w+' in '.*/wall_000002\.h5': No space left on device"),
         post="io_failure_post"),
    dict(C("io_xdmf_step_rank1_only", 2, TINY, args=IO_ARGS, env={"LAMINA_FAULT_IO": "xdmf:30:1"}, status=1,
           limit=60, regex=r"lamina: error: rank 1 failed: cannot write dataset '\w+' in '.*/wall_000002\.h5': No "
                           r"space left on device"), post="io_failure_post"),
    dict(C("io_csv_row", 1, TINY, args=IO_ARGS, env={"LAMINA_FAULT_IO": "csv:11"}, status=1, limit=60,
           regex=r"lamina: error: cannot write a row to '.*/steps\.csv': No space left on device"),
         post="io_failure_post"),
    dict(C("io_csv_row_2ranks", 2, TINY, args=IO_ARGS, env={"LAMINA_FAULT_IO": "csv:11"}, status=1, limit=60,
           regex=r"lamina: error: cannot write a row to '.*/steps\.csv': No space left on device"),
         post="io_failure_post"),
    dict(C("io_csv_newton_row_2ranks", 2, TINY.replace("type = direct", "type = facsi"), args=IO_ARGS,
           env={"LAMINA_FAULT_IO": "csv:10"}, status=1, limit=60,
           regex=r"lamina: error: cannot write a row to '.*/newton\.csv': No space left on device"),
         post="io_failure_post"),
    dict(C("io_ckpt_data", 1, TINY, args=IO_ARGS, env={"LAMINA_FAULT_IO": "ckpt_data:50"}, status=1, limit=60,
           regex=r"lamina: error: cannot write dataset '[\w.]+' of checkpoint '.*/checkpoint_00000003\.h5\.tmp': No "
                 r"space left on device"), post="io_failure_post"),
    dict(C("io_ckpt_data_2ranks", 2, TINY, args=IO_ARGS, env={"LAMINA_FAULT_IO": "ckpt_data:50"}, status=1,
           limit=60, regex=r"lamina: error: cannot write dataset '[\w.]+' of checkpoint "
                           r"'.*/checkpoint_00000003\.h5\.tmp': No space left on device"), post="io_failure_post"),
    dict(C("io_ckpt_data_rank1_only", 2, TINY, args=IO_ARGS, env={"LAMINA_FAULT_IO": "ckpt_data:50:1"}, status=1,
           limit=60, regex=r"lamina: error: rank 1 failed: cannot write dataset '[\w.]+' of checkpoint "
                           r"'.*/checkpoint_00000003\.h5\.tmp': No space left on device"), post="io_failure_post"),
    dict(C("io_ckpt_rename", 1, TINY, args=IO_ARGS, env={"LAMINA_FAULT_IO": "ckpt_rename:2"}, status=1, limit=60,
           regex=r"lamina: error: cannot rename '.*/checkpoint_00000002\.h5\.tmp' to '.*/checkpoint_00000002\.h5': No "
                 r"space left on device"), post="io_failure_post"),
    dict(C("io_ckpt_rename_2ranks", 2, TINY, args=IO_ARGS, env={"LAMINA_FAULT_IO": "ckpt_rename:2"}, status=1,
           limit=60, regex=r"lamina: error: cannot rename '.*/checkpoint_00000002\.h5\.tmp' to "
                           r"'.*/checkpoint_00000002\.h5': No space left on device"), post="io_failure_post"),
    dict(C("io_run_json", 1, TINY, args=IO_ARGS, env={"LAMINA_FAULT_IO": "run_json:2"}, status=1, limit=60,
           regex=r"lamina: error: cannot write '.*/run\.json': cannot create '.*/run\.json\.tmp\.\d+': No space left "
                 r"on device"), post="io_failure_post"),
    dict(C("io_run_json_2ranks", 2, TINY, args=IO_ARGS, env={"LAMINA_FAULT_IO": "run_json:2"}, status=1, limit=60,
           regex=r"lamina: error: cannot write '.*/run\.json': cannot create '.*/run\.json\.tmp\.\d+': No space left "
                 r"on device"), post="io_failure_post"),
]
SIGKILL_CASE = "sigkill_hdf5"


def mpi(n):
    return ["mpiexec", "--oversubscribe", "-n", str(n)] if n > 1 else []


def write_files(d, case):
    for name, content in case["files"].items():
        path = os.path.join(d, name)
        if callable(content):
            content(path)
        elif content == "FIFO":
            os.mkfifo(path)
        elif isinstance(content, tuple):
            with open(path, "wb") as f:
                f.truncate(content[1])
        else:
            with open(path, "wb") as f:
                f.write(content if isinstance(content, bytes) else content.encode())
    if case["ini"] is not None:
        with open(os.path.join(d, "case.ini"), "wb") as f:
            f.write(case["ini"] if isinstance(case["ini"], bytes) else case["ini"].encode())


def kill_group(p):
    try:
        os.killpg(p.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass


def leftovers(tag):
    """PIDs of processes whose command line contains tag (ranks that outlived mpiexec)."""
    pids = []
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            cmd = open("/proc/%s/cmdline" % pid, "rb").read().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue
        if tag in cmd and int(pid) != os.getpid() and "run_faults.py" not in cmd:
            pids.append(int(pid))
    return pids


def first_message(err):
    lines = [l for l in err.splitlines() if l.strip()]
    for l in lines:
        if l.startswith("lamina: error:") or l.startswith("warning:"):
            return l
    return lines[0] if lines else ""


def run_case(case):
    if case.get("proc"):
        return globals()[case["proc"]](case)
    d = os.path.join(WORK, case["name"])
    subprocess.run(["rm", "-rf", d], check=True)
    os.makedirs(d)
    write_files(d, case)
    if case.get("setup"):  # a custom set-up (the restart outputs cases)
        case["setup"](d)
    data = case["data"].replace("{dir}", d)
    if data == "case.ini":
        data = os.path.join(d, "case.ini")
    args = [a.replace("{dir}", d) for a in case["args"]]
    if not any(a.startswith("output.directory") for a in args):
        args += ["-s", "output.directory=" + os.path.join(d, "out")]
    cmd = mpi(case["ranks"]) + [LAMINA, "run", data] + args
    env = dict(os.environ, **case["env"])
    t0 = time.time()
    p = subprocess.Popen(cmd, cwd=d, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         start_new_session=True)
    try:
        out, err = p.communicate(timeout=case["limit"])
        status = p.returncode
    except subprocess.TimeoutExpired:
        kill_group(p)
        out, err = p.communicate()
        status = "timeout"
    secs = time.time() - t0
    err = err.decode(errors="replace")
    problems = []
    if status != case["status"]:
        problems.append("exit status %s, expected %s" % (status, case["status"]))
    if not re.search(case["regex"], err, re.S):
        problems.append("stderr does not match /%s/" % case["regex"])
    left = leftovers(d)
    if left:
        problems.append("processes left running: %s" % left)
        for pid in left:
            os.kill(pid, signal.SIGKILL)
    if case.get("post"):  # further checks of the case's outputs (a function of this file, by name)
        problems += globals()[case["post"]](case, d, os.path.join(d, "out"), data)
    with open(os.path.join(d, "stderr.txt"), "w") as f:
        f.write(err)
    return dict(case, status_got=status, secs=secs, message=first_message(err), problems=problems,
                input=describe(case, data, args))


def describe(case, data, args):
    if case["ini"] is None:
        what = "data file " + os.path.basename(data) if data != "/dev/zero" else "data file /dev/zero"
    else:
        text = case["ini"] if isinstance(case["ini"], str) else case["ini"].decode(errors="replace")
        what = "data file: " + (repr(text[:60]) if text != TINY and not text.startswith(TINY) else
                                "tiny tube" + (" + " + repr(text[len(TINY):][:50]) if text != TINY else ""))
    extra = [a for a in args if a != "-s" and "output.directory" not in a]
    if extra:
        what += "; -s " + " -s ".join(extra)
    if case["env"]:
        what += "; " + " ".join("%s=%s" % kv for kv in case["env"].items())
    if case["files"]:
        what += "; files " + ", ".join(case["files"])
    return what.replace("|", "\\|").replace("\\x00", "\\0")


# --- SIGKILL while writing HDF5 steps ------------------------------------------------------------
def csv_problems(path):
    """Rows of a CSV log that do not parse: every newline-terminated row has the header's column count
    and a numeric first column (a last row cut by the kill, without newline, is allowed)."""
    if not os.path.exists(path):
        return ["%s missing" % os.path.basename(path)]
    text = open(path, errors="replace").read()
    lines = text.split("\n")
    complete = lines[:-1]
    if not complete:
        return ["%s has no header" % os.path.basename(path)]
    ncol = len(complete[0].split(","))
    bad = []
    for i, row in enumerate(complete[1:], 2):
        cols = row.split(",")
        if len(cols) != ncol or not cols[0].isdigit():
            bad.append("%s:%d: %r" % (os.path.basename(path), i, row[:60]))
    return bad


def count_steps(path):
    try:
        return open(path).read().count('GridType="Uniform"')
    except OSError:
        return 0


def run_sigkill():
    name = SIGKILL_CASE
    d = os.path.join(WORK, name)
    subprocess.run(["rm", "-rf", d], check=True)
    os.makedirs(d)
    with open(os.path.join(d, "case.ini"), "w") as f:
        f.write(TINY.replace("end = 5e-4", "end = 0.05").replace("type = direct", "type = facsi"))  # newton.csv
    out = os.path.join(d, "out")
    cmd = mpi(2) + [LAMINA, "run", os.path.join(d, "case.ini"), "-s", "output.directory=" + out]
    t0 = time.time()
    p = subprocess.Popen(cmd, cwd=d, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, start_new_session=True)
    problems, steps_at_kill = [], 0
    while time.time() - t0 < 150 and p.poll() is None:
        steps_at_kill = count_steps(os.path.join(out, "fluid.xdmf"))
        if steps_at_kill >= 3:
            break
        time.sleep(0.2)
    if p.poll() is not None:
        problems.append("the run ended (status %s) before it was killed" % p.returncode)
    if steps_at_kill < 3:
        problems.append("fewer than 3 XDMF steps after 150 s")
    # a hard crash: SIGKILL to mpiexec's process group and to every rank (Open MPI puts the ranks in
    # process groups of their own), then wait until all are gone
    t_kill = time.time()
    ranks = leftovers(d)
    kill_group(p)
    for pid in ranks:
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    p.communicate()
    while leftovers(d) and time.time() - t_kill < 10:
        time.sleep(0.1)
    secs = time.time() - t_kill
    if leftovers(d):
        problems.append("processes still running 10 s after SIGKILL: %s" % leftovers(d))
    total_steps, items = 0, []
    for x in ("fluid.xdmf", "wall.xdmf", "interface.xdmf"):
        path = os.path.join(out, x)
        try:
            s, it = xdmf_items(path)
        except (OSError, ET.ParseError) as e:
            problems.append("%s does not parse: %s" % (x, e))
            continue
        total_steps += s
        items += it
    r = subprocess.run([H5_READBACK] + items, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    readback = r.stdout.decode(errors="replace").strip().splitlines()
    if r.returncode != 0:
        problems.append("XDMF steps that do not read back: " + "; ".join(readback[:5]))
    for c in ("steps.csv", "newton.csv"):
        problems += csv_problems(os.path.join(out, c))
    msg = "killed after %d fluid steps; %d XDMF steps in 3 files, %s" % (
        steps_at_kill, total_steps, readback[-1] if readback else "no readback output")
    return dict(name=name, ranks=2, status=-9, status_got=p.returncode, secs=secs, message=msg, problems=problems,
                input="tiny tube, FaCSI, 100 steps, output.every = 1; SIGKILL to mpiexec and both ranks after 3 "
                      "XDMF steps")


# --- output-directory lock and smaller items (issue 21) -------------------------------------------
TUBE = os.path.join(SRC, "data", "tube.ini")


def lock_start(case, d, args, ranks=None):
    """Popen of `lamina run` with args in case directory d (a new session: the group can be killed)."""
    cmd = mpi(ranks or case["ranks"]) + [LAMINA, "run"] + args
    return subprocess.Popen(cmd, cwd=d, stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True)


def lock_wait(p, limit):
    try:
        out, err = p.communicate(timeout=limit)
        return p.returncode, out.decode(errors="replace"), err.decode(errors="replace")
    except subprocess.TimeoutExpired:
        kill_group(p)
        out, err = p.communicate()
        return "timeout", out.decode(errors="replace"), err.decode(errors="replace")


def lock_until(cond, limit):
    t0 = time.time()
    while time.time() - t0 < limit and not cond():
        time.sleep(0.05)
    return cond()


def lock_fresh(case):
    d = os.path.join(WORK, case["name"])
    subprocess.run(["rm", "-rf", d], check=True)
    os.makedirs(d)
    return d


def lock_ranks(d):
    """PIDs of the lamina processes (not mpiexec) whose command line names d."""
    pids = []
    for pid in leftovers(d):
        try:
            exe = open("/proc/%d/cmdline" % pid, "rb").read().split(b"\0")[0].decode(errors="replace")
        except OSError:
            continue
        if exe == LAMINA:
            pids.append(pid)
    return pids


def lock_result(case, t0, status, err, problems, what):
    return dict(case, status_got=status, secs=time.time() - t0, message=first_message(err), problems=problems,
                input=what)


def lock_concurrent(case):
    """The issue's repro: two runs of data/tube.ini at once in one directory, the second with another
    amplitude. The second is refused (exit 2) naming the first; the first completes, steps.csv has every
    step once, run.json/run.ini are the first run's, the lock is gone at the end."""
    d = lock_fresh(case)
    out = os.path.join(d, "d")
    common = [TUBE, "-s", "output.directory=" + out, "-s", "time.end=0.004", "-s", "checkpoint.every=2"]
    t0 = time.time()
    first = lock_start(case, d, common)
    problems = []
    if not lock_until(lambda: os.path.exists(os.path.join(out, "lamina.lock")), 60):
        problems.append("the first run made no lamina.lock in 60 s")
    t1 = time.time()
    second = lock_start(case, d, common + ["-s", "inlet.amplitude=2e4"])
    st2, _, err2 = lock_wait(second, case["limit"])
    secs2 = time.time() - t1
    st1, _, err1 = lock_wait(first, case["limit"])
    if st2 != 2:
        problems.append("second run: exit status %s, expected 2" % st2)
    want = r"output directory '.*' is in use by another run: .*lamina\.lock is held by host \S+, PID \d+, started " \
           r"\d{4}-\d\d-\d\dT[\d:]+Z, command '.*lamina run .*tube\.ini .*checkpoint\.every=2'"
    if not re.search(want, err2):
        problems.append("second run's message does not name the first: %r" % first_message(err2)[:200])
    if st1 != 0:
        problems.append("first run: exit status %s, expected 0: %s" % (st1, first_message(err1)[:200]))
    steps = [r.split(",")[0] for r in open(os.path.join(out, "steps.csv")).read().split("\n")[1:] if r] \
        if os.path.exists(os.path.join(out, "steps.csv")) else []
    if steps != [str(i) for i in range(1, 9)]:
        problems.append("steps.csv steps %s, expected 1..8 once each" % steps)
    ini = open(os.path.join(out, "run.ini")).read() if os.path.exists(os.path.join(out, "run.ini")) else ""
    if "20000" in ini or "2e+04" in ini or "2e4" in ini:
        problems.append("run.ini holds the second run's amplitude")
    if os.path.exists(os.path.join(out, "lamina.lock")):
        problems.append("lamina.lock left after the first run ended")
    with open(os.path.join(d, "stderr.txt"), "w") as f:
        f.write(err2)
    r = lock_result(case, t1, st2, err2, problems, "2 x data/tube.ini -s time.end=0.004 -s checkpoint.every=2 at "
                    "once in one directory, the second with -s inlet.amplitude=2e4; status and message of the second")
    r["secs"] = secs2
    return r


def lock_stale_sigkill(case):
    """A run killed by SIGKILL leaves its lock: the next run is refused (exit 2, 'stale', --force), with
    --force it runs (exit 0) and removes the dead PID's run.json.tmp.<pid>, saying so."""
    d = lock_fresh(case)
    out = os.path.join(d, "out")
    with open(os.path.join(d, "case.ini"), "w") as f:
        f.write(TINY.replace("end = 5e-4", "end = 0.05"))
    args = [os.path.join(d, "case.ini"), "-s", "output.directory=" + out]
    t0 = time.time()
    p = lock_start(case, d, args)
    problems = []
    if not lock_until(lambda: os.path.exists(os.path.join(out, "steps.csv")), 120):
        problems.append("no steps.csv after 120 s")
    pid = p.pid
    kill_group(p)
    p.communicate()
    if not os.path.exists(os.path.join(out, "lamina.lock")):
        problems.append("no lamina.lock after SIGKILL")
    tmp = os.path.join(out, "run.json.tmp.%d" % pid)
    open(tmp, "w").write("{")  # what a SIGKILL during a run.json write leaves
    t1 = time.time()
    st, _, err = lock_wait(lock_start(case, d, args + ["-s", "time.end=5e-4"]), case["limit"])
    secs = time.time() - t1
    want = r"output directory '.*' has a stale lock: .*lamina\.lock of host \S+, PID %d, started .*, and PID %d is " \
           r"not running on this host .*run again with --force" % (pid, pid)
    if st != 2:
        problems.append("without --force: exit status %s, expected 2" % st)
    if not re.search(want, err):
        problems.append("without --force: message %r" % first_message(err)[:200])
    if not os.path.exists(tmp):
        problems.append("the refused run removed %s" % tmp)
    stf, outf, errf = lock_wait(lock_start(case, d, args + ["-s", "time.end=5e-4", "--force"]), case["limit"])
    if stf != 0:
        problems.append("with --force: exit status %s, expected 0: %s" % (stf, first_message(errf)[:200]))
    if not re.search(r"taking over the stale lock .* PID %d is not running on this host \(--force\)" % pid, errf):
        problems.append("with --force: no 'taking over the stale lock' warning")
    if os.path.exists(tmp) or not re.search(r"removed the stale temporary file .*run\.json\.tmp\.%d" % pid, errf):
        problems.append("with --force: %s not removed or not logged" % os.path.basename(tmp))
    with open(os.path.join(d, "stderr.txt"), "w") as f:
        f.write(err + errf)
    r = lock_result(case, t0, st, err, problems, "tiny tube killed by SIGKILL after its first step; run again "
                    "without, then with --force (a run.json.tmp.<pid> of the killed PID left in the directory)")
    r["secs"] = secs
    return r


def lock_symlink_loop(case):
    """output.directory a symbolic link to itself: exit 2, 'symbolic-link loop (ELOOP'."""
    d = lock_fresh(case)
    with open(os.path.join(d, "case.ini"), "w") as f:
        f.write(TINY)
    os.symlink("loop", os.path.join(d, "loop"))
    t0 = time.time()
    st, _, err = lock_wait(lock_start(case, d, [os.path.join(d, "case.ini"), "-s", "output.directory=loop/out"]),
                           case["limit"])
    problems = [] if st == 2 else ["exit status %s, expected 2" % st]
    if not re.search(r"cannot create directory 'loop/out': 'loop' is a symbolic-link loop \(ELOOP", err):
        problems.append("message %r" % first_message(err)[:200])
    return lock_result(case, t0, st, err, problems, "output.directory=loop/out, loop -> loop")


def lock_second_sigterm(case):
    """SIGTERM to every rank process, a second one 0.05 s later: exit status 4 (docs/running.md "Signals").
    On 2 ranks once the time loop runs (after METIS, which reset the handler to SA_RESETHAND); on 1 rank
    0.4 s after the start (during MPI_Init / set-up)."""
    d = lock_fresh(case)
    out = os.path.join(d, "out")
    with open(os.path.join(d, "case.ini"), "w") as f:
        f.write(TINY.replace("end = 5e-4", "end = 0.05"))
    # 2 ranks: data/tube.ini with FaCSI, whose substructured Cholesky set-up calls METIS (as the run)
    args = [TUBE, "-s", "time.end=0.02"] if case["ranks"] > 1 else [os.path.join(d, "case.ini")]
    t0 = time.time()
    p = lock_start(case, d, args + ["-s", "output.directory=" + out])
    problems = []
    if case["ranks"] > 1:
        steps = os.path.join(out, "steps.csv")  # a row: step 1 (and FaCSI's set-up) done
        if not lock_until(lambda: os.path.exists(steps) and open(steps).read().count("\n") >= 2, 90):
            problems.append("no step in steps.csv after 90 s")
        pids = lock_ranks(d)
    else:
        time.sleep(0.4)
        pids = [p.pid]
    for _ in range(2):  # the second 0.05 s after the first: before a fast step and its checkpoint end the run
        for pid in pids:
            try:
                os.kill(pid, signal.SIGTERM)
            except ProcessLookupError:
                pass
        time.sleep(0.05)
    st, _, err = lock_wait(p, case["limit"])
    if st != 4:
        problems.append("exit status %s, expected 4" % st)
    if err.count("second termination signal: exiting immediately") != case["ranks"] or "exited on signal" in err:
        problems.append("%d 'second termination signal' message(s) for %d rank(s)%s" % (
            err.count("second termination signal"), case["ranks"], "; a rank was killed by the signal"
            if "exited on signal" in err else ""))
    left = lock_ranks(d)
    if left:
        problems.append("processes left running: %s" % left)
        for pid in left:
            os.kill(pid, signal.SIGKILL)
    return lock_result(case, t0, st, err, problems, "SIGTERM to %s, again 0.05 s later" % (
        "both ranks in the time loop" if case["ranks"] > 1 else "the process 0.4 s after its start"))


# --- I/O errors and a full disk (issue 21) -------------------------------------------------------
IO_FALLBACK_CASE = "io_restart_latest_fallback"
IO_FULL_DISK_CASES = (("io_full_disk_tmpfs", 1), ("io_full_disk_tmpfs_2ranks", 2))


def io_outputs_problems(out):
    """Temporary files, and XDMF step files that no index lists, left in out."""
    names = os.listdir(out) if os.path.isdir(out) else []
    problems = []
    tmp = sorted(n for n in names if ".tmp" in n)
    if tmp:
        problems.append("temporary files left: %s" % tmp)
    for block in ("fluid", "wall", "interface"):
        index = os.path.join(out, block + ".xdmf")
        listed = set(re.findall(r"(%s_\d{6}\.h5):/" % block, open(index).read())) if os.path.exists(index) else set()
        files = {n for n in names if re.fullmatch(r"%s_\d{6}\.h5" % block, n)}
        if files - listed:
            problems.append("step files not listed in %s.xdmf: %s" % (block, sorted(files - listed)))
    return problems


def io_run_json_status(out):
    try:
        with open(os.path.join(out, "run.json")) as f:
            return json.load(f).get("status")
    except (OSError, ValueError) as e:
        return "unreadable (%s)" % e


def io_restart_check(data, out, ranks=1):
    """`--restart latest` from out up to the newest checkpoint's own time (no step): it must read that
    checkpoint and exit 0. Returns the problems."""
    ckpts = sorted(n for n in os.listdir(out) if re.fullmatch(r"checkpoint_\d+\.h5", n))
    if not ckpts:
        return ["no checkpoint left in %s" % out]
    step = int(ckpts[-1][len("checkpoint_"):-3])
    cmd = mpi(ranks) + [LAMINA, "run", data, "-s", "output.directory=" + out, "--restart", "latest",
                        "-s", "time.end=%.17g" % (step * 5e-4)]
    try:
        r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, timeout=60)
    except subprocess.TimeoutExpired:
        return ["--restart latest did not end within 60 s"]
    text = r.stdout.decode(errors="replace")
    if r.returncode != 0 or not re.search(r"restart from .*%s" % re.escape(ckpts[-1]), text):
        return ["--restart latest from %s: status %d, %s" % (ckpts[-1], r.returncode, first_message(text)[:160])]
    return []


def io_failure_post(case, d, out, data):
    """After a failed write: run.json says failed, nothing half-written is left, the last checkpoint restarts."""
    problems = []
    status = io_run_json_status(out)
    if status != "failed":
        problems.append("run.json status %r, expected 'failed'" % status)
    problems += io_outputs_problems(out)
    problems += io_restart_check(data, out)
    return problems


def io_result(name, ranks, status, status_got, secs, message, problems, what):
    return dict(name=name, ranks=ranks, status=status, status_got=status_got, secs=secs, message=message,
                problems=problems, input=what)


def run_restart_fallback():
    """--restart latest past a newest checkpoint that fails its checksum (one data byte flipped) and a
    truncated one: the older valid one is used and every refused one is named with its reason."""
    import h5py
    name = IO_FALLBACK_CASE
    d = os.path.join(WORK, name)
    subprocess.run(["rm", "-rf", d], check=True)
    os.makedirs(d)
    data, out = os.path.join(d, "case.ini"), os.path.join(d, "out")
    with open(data, "w") as f:
        f.write(TINY)
    subprocess.run([LAMINA, "run", data, "-s", "output.directory=" + out] + IO_ARGS, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL, timeout=120)
    c3, c2 = (os.path.join(out, "checkpoint_%08d.h5" % k) for k in (3, 2))
    with h5py.File(c3, "r") as f:
        off = f["X.u"].id.get_offset()
    with open(c3, "r+b") as f:  # same size, valid HDF5: only the checksum sees it
        f.seek(off + 8 * 5)
        b = f.read(1)
        f.seek(off + 8 * 5)
        f.write(bytes([b[0] ^ 0x10]))
    with open(c2, "r+b") as f:
        f.truncate(3000)
    t0 = time.time()
    r = subprocess.run([LAMINA, "run", data, "-s", "output.directory=" + out, "--restart", "latest"] + IO_ARGS,
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, timeout=120)
    secs = time.time() - t0
    text = r.stdout.decode(errors="replace")
    problems = [] if r.returncode == 0 else ["exit status %d, expected 0" % r.returncode]
    for rx in (r"refused: checkpoint '.*checkpoint_00000003\.h5': dataset 'X\.u' fails its checksum",
               r"refused: checkpoint '.*checkpoint_00000002\.h5' \(3000 bytes\) is incomplete or truncated",
               r"using '.*checkpoint_00000001\.h5', the newest valid checkpoint \(2 newer one\(s\) refused\)",
               r"restart from .*checkpoint_00000001\.h5: step 1"):
        if not re.search(rx, text):
            problems.append("output does not match /%s/" % rx)
    msg = next((l for l in text.splitlines() if "using '" in l), first_message(text))
    return io_result(name, 1, 0, r.returncode, secs, msg, problems,
                     "3 checkpoints; newest with a flipped data byte, the next truncated; --restart latest")


def run_full_disk(name, ranks):
    """The issue's repro: a 3 MB tmpfs as output directory, a checkpoint after every step, keep all, until the
    disk is full: exit 1 naming the file and ENOSPC, within the limit (no hang), run.json failed, no temporary
    file, the last checkpoint restarts (from a copy: the tmpfs is full). Skipped if mount is not permitted."""
    d = os.path.join(WORK, name)
    subprocess.run(["rm", "-rf", d], check=True)
    mnt = os.path.join(d, "mnt")
    os.makedirs(mnt)
    data, out = os.path.join(d, "case.ini"), os.path.join(mnt, "out")
    with open(data, "w") as f:
        f.write(TINY.replace("end = 5e-4", "end = 0.05"))
    m = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=3m", "tmpfs", mnt], stdout=subprocess.PIPE,
                       stderr=subprocess.STDOUT)
    what = "tiny tube, 100 steps, 3 MB tmpfs output, checkpoint.every = 1, keep = 0, output.every = 1000"
    if m.returncode != 0:
        why = m.stdout.decode(errors="replace").strip()
        print("%s: skipped: mount -t tmpfs not permitted (%s)" % (name, why), flush=True)
        return io_result(name, ranks, 1, "skipped", 0.0, "skipped: mount not permitted: " + why, [], what)
    try:
        cmd = mpi(ranks) + [LAMINA, "run", data, "-s", "output.directory=" + out, "-s", "output.every=1000",
                            "-s", "checkpoint.every=1", "-s", "checkpoint.keep=0"]
        t0 = time.time()
        p = subprocess.Popen(cmd, cwd=d, stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True)
        try:
            _, err = p.communicate(timeout=120)
            status = p.returncode
        except subprocess.TimeoutExpired:
            kill_group(p)
            for pid in leftovers(d):
                os.kill(pid, signal.SIGKILL)
            _, err = p.communicate()
            status = "timeout"
        secs = time.time() - t0
        err = err.decode(errors="replace")
        problems = [] if status == 1 else ["exit status %s, expected 1" % status]
        rx = (r"lamina: error: (rank \d+ failed: )?cannot \w+ [^\n]*'%s/[^']+'[^\n]*: No space left on device"
              % re.escape(out))
        if not re.search(rx, err):
            problems.append("stderr does not match /%s/" % rx)
        st = io_run_json_status(out)
        if st != "failed":
            problems.append("run.json status %r, expected 'failed'" % st)
        problems += io_outputs_problems(out)
        copy = os.path.join(d, "copy")
        subprocess.run(["cp", "-a", out, copy], check=True)
        problems += io_restart_check(data, copy, ranks)
        nck = len([n for n in os.listdir(out) if re.fullmatch(r"checkpoint_\d+\.h5", n)])
        msg = "%s (%d checkpoints kept)" % (first_message(err), nck)
    finally:
        subprocess.run(["umount", mnt])
    return io_result(name, ranks, 1, status, secs, msg, problems, what)


def io_custom_cases():
    """The custom procedures of this block that ONLY selects, run in order."""
    results = []
    if not ONLY or ONLY.search(IO_FALLBACK_CASE):
        results.append(run_restart_fallback())
    for name, ranks in IO_FULL_DISK_CASES:
        if not ONLY or ONLY.search(name):
            results.append(run_full_disk(name, ranks))
    return results


def table(results):
    rows = ["| case | input | ranks | exit status (expected) | seconds | first line of the message | result |",
            "|---|---|---|---|---|---|---|"]
    for r in results:
        msg = r["message"].replace("|", "\\|")
        if len(msg) > 200:
            msg = msg[:200] + "..."
        rows.append("| %s | %s | %d | %s (%s) | %.1f | %s | %s |" % (
            r["name"], r["input"], r["ranks"], r["status_got"], r["status"], r["secs"], msg,
            "pass" if not r["problems"] else "FAIL: " + "; ".join(r["problems"]).replace("|", "\\|")))
    return "\n".join(rows) + "\n"


def main():
    os.makedirs(WORK, exist_ok=True)
    results = []
    for case in CASES:
        if ONLY and not ONLY.search(case["name"]):
            continue
        r = run_case(case)
        results.append(r)
        print("%-32s %-7s status %-7s %5.1f s  %s" % (r["name"], "ok" if not r["problems"] else "FAILED",
                                                     r["status_got"], r["secs"], r["message"][:110]), flush=True)
        for pr in r["problems"]:
            print("    " + pr)
    if not ONLY or ONLY.search(SIGKILL_CASE):
        r = run_sigkill()
        results.append(r)
        print("%-32s %-7s %5.1f s to exit  %s" % (r["name"], "ok" if not r["problems"] else "FAILED", r["secs"],
                                                 r["message"]), flush=True)
        for pr in r["problems"]:
            print("    " + pr)
    for r in io_custom_cases():  # I/O errors and a full disk (issue 21)
        results.append(r)
        print("%-32s %-7s status %-7s %5.1f s  %s" % (r["name"], "ok" if not r["problems"] else "FAILED",
                                                     r["status_got"], r["secs"], r["message"][:110]), flush=True)
        for pr in r["problems"]:
            print("    " + pr)
    with open(os.path.join(WORK, "faults.md"), "w") as f:
        f.write("# Fault injection (tests/fault/run_faults.py)\n\n")
        f.write("`lamina run` on hostile inputs; exit status 2 = input error (docs/running.md \"Exit status\"), "
                "-9 = killed by SIGKILL. Seconds: wall time to exit (for sigkill_hdf5: from the kill to the exit "
                "of mpiexec).\n\n")
        f.write(table(results))
    nfail = sum(1 for r in results if r["problems"])
    print("%d case(s), %d failed; table in %s" % (len(results), nfail, os.path.join(WORK, "faults.md")))
    return 1 if nfail else 0


if __name__ == "__main__":
    sys.exit(main())
