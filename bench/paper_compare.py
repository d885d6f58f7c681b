#!/usr/bin/python3
"""The paper's section 4.2 statements checked on runs of the paper-level cases (docs/cases.md "The paper's load
level"; issue 20 item 6).

usage: paper_compare.py CASE4_OUT [CASE2_OUT]

CASE4_OUT: output.directory of data/stenosis_case4.ini run through t = 0.75 s (output.every dividing 10 ms steps);
CASE2_OUT: of data/stenosis_case2.ini run through t = 0.3 s (thick layer only, same variable E). Both need the
probe line theta = 90 deg (the paper's red line of figure 5(b), over the plaque; plaque support z in [2, 4] cm).
Prints, from probe_theta90.csv (interface displacement along the line):
  - t = 0.1 s: mean u_r of the healthy wall (z < 2 or z > 4, 0.25 cm from the clamps): the paper: "pulled into the
    lumen" (negative);
  - t = 0.3 s: max u_r of case 2 over case 4 (figure 7(b): "20 % larger" with one thick layer);
  - t = 0.3 s: the largest |du_r/dz| near the plaque's proximal end (z in [1.5, 2.5]) and distal end ([3.5, 4.5])
    (figure 7(b): "high displacement gradients, especially near the proximal site");
  - t = 0.25 s and 0.75 s: max |d| of the interface proximal (z in [0.25, 2]) and distal ([4, 5.75]) of the plaque
    (figure 10: systole larger proximal, diastole larger downstream).
"""
import csv
import sys


def probe(out):
    rows = list(csv.DictReader(open(out + "/probe_theta90.csv")))
    by = {}
    for r in rows:
        by.setdefault(round(float(r["time"]), 6), []).append(r)
    for t in by:
        by[t].sort(key=lambda r: float(r["z"]))
    return by


def at(by, t):
    k = round(t, 6)
    if k not in by:
        sys.exit("no probe rows at t = %g s (have %s ... %s)" % (t, min(by), max(by)))
    return [(float(r["z"]), float(r["u_r"]), (float(r["u_r"]) ** 2 + float(r["u_theta"]) ** 2 +
                                               float(r["u_z"]) ** 2) ** 0.5) for r in by[k]]


def main():
    c4 = probe(sys.argv[1])
    print("| statement (paper §4.2) | lamina (paper-level case 4%s) | agrees |" % (", case 2" if len(sys.argv) > 2 else ""))
    print("|---|---|---|")
    p = at(c4, 0.1)
    h = [u for z, u, _ in p if (0.25 < z < 2) or (4 < z < 5.75)]
    m = sum(h) / len(h)
    print("| t = 0.1 s: the healthy wall is pulled into the lumen | mean u_r of the healthy wall %.3e cm | %s |"
          % (m, "yes" if m < 0 else "no"))
    p = at(c4, 0.3)

    def grad(lo, hi):
        g = 0
        for (z0, u0, _), (z1, u1, _) in zip(p, p[1:]):
            if lo <= z0 and z1 <= hi and z1 > z0:
                g = max(g, abs(u1 - u0) / (z1 - z0))
        return g
    gp, gd = grad(1.5, 2.5), grad(3.5, 4.5)
    print("| t = 0.3 s: high displacement gradients, especially near the proximal site | max \\|du_r/dz\\| proximal "
          "%.3e, distal %.3e (ratio %.2f) | %s |" % (gp, gd, gp / gd if gd else float("inf"), "yes" if gp > gd else "no"))
    if len(sys.argv) > 2:
        c2 = probe(sys.argv[2])
        u4 = max(u for _, u, _ in at(c4, 0.3))
        u2 = max(u for _, u, _ in at(c2, 0.3))
        r = u2 / u4
        print("| t = 0.3 s: one thick layer gives 20 %% larger max displacement (figure 7(b)) | max u_r case 2 / case 4 "
              "= %.3e / %.3e = %.3f | %s |" % (u2, u4, r, "yes (±5 %)" if abs(r - 1.2) <= 0.05 else "no"))
    for t, want in ((0.25, "proximal"), (0.75, "distal")):
        p = at(c4, t)
        dp = max(d for z, _, d in p if 0.25 < z < 2)
        dd = max(d for z, _, d in p if 4 < z < 5.75)
        got = "proximal" if dp > dd else "distal"
        print("| t = %.2f s: larger displacement %s of the atheroma (figure 10) | max \\|d\\| proximal %.3e, distal "
              "%.3e cm | %s |" % (t, "proximal" if want == "proximal" else "downstream", dp, dd,
                                  "yes" if got == want else "no"))


if __name__ == "__main__":
    main()
