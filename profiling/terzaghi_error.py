#!/usr/bin/env python3
"""Terzaghi's column against its series, per time factor T, for any scene overrides.

    python3 profiling/terzaghi_error.py [--exe build/periporo] [--set key=value ...]

Runs inputs/terzaghi_1d.yaml (with the overrides) to T = 1 with outputs at T = 0.02, 0.05,
0.1, 0.2, 0.5, 1, and prints the largest |p - p_exact| / p0 over the probe line at each T.
The series and c_v = k (K + 4 mu/3) / (rho_w g) use the scene's constants (as tests/t506
does), with k from the overrides when they set material.hydraulic_conductivity.  The runs go
to build/terzaghi-error/ (a temporary folder per call).
"""
import argparse, csv, math, os, shutil, subprocess, sys, tempfile

K, MU, RHOW, G, H, P0 = 2.2e6, 1.67e6, 1000.0, 9.81, 0.1, 1e4
TS = [0.02, 0.05, 0.1, 0.2, 0.5, 1.0]


def exact(y, t, cv):
    z, s = H - y, 0.0
    for m in range(400):
        M = math.pi * (2 * m + 1) / 2
        s += 2 * P0 / M * math.sin(M * z / H) * math.exp(-M * M * cv * t / (H * H))
    return s


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--exe", default="build/periporo")
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--profile", type=float, help="also print p - p_exact along the line at this T")
    a = ap.parse_args()
    k = 1e-7
    for s in a.set:
        if s.startswith("material.hydraulic_conductivity="):
            v = s.split("=", 1)[1].replace("m/s", "").strip()
            k = float(v)
    cv = k * (K + 4 * MU / 3) / (RHOW * G)
    times = [float(f"{T * H * H / cv:.6g}") for T in TS]
    root = os.path.join("build", "terzaghi-error")
    os.makedirs(root, exist_ok=True)
    out = tempfile.mkdtemp(dir=root)
    cmd = [a.exe, "run", "inputs/terzaghi_1d.yaml", "-o", out, "--quiet",
           "--set", "output.pictures=false", "--set", f"time.end={times[-1]:.6g}s",
           "--set", "output.times=[" + ",".join(f"{t:.6g}s" for t in times) + "]"]
    for s in a.set:
        cmd += ["--set", s]
    r = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if r.returncode != 0:
        sys.exit("run failed: " + r.stderr.strip())
    rows = list(csv.DictReader(open(os.path.join(out, "probes.csv"))))
    errs = []
    for T, t in zip(TS, times):
        near = [row for row in rows if abs(float(row["time"]) - t) <= 1e-6 * t + 1e-9]
        if not near:
            sys.exit(f"no probe row at t = {t} s: times " + str(sorted({row["time"] for row in rows})))
        e = max(abs(float(row["p"]) - exact(float(row["y"]), t, cv)) for row in near) / P0
        errs.append(e)
    print(" ".join(f"T={T:g}:{100 * e:.2f}%" for T, e in zip(TS, errs)))
    if a.profile:
        t = float(f"{a.profile * H * H / cv:.6g}")
        if t not in times:
            sys.exit(f"--profile {a.profile}: not one of the output times {TS}")
        for row in rows:
            if abs(float(row["time"]) - t) <= 1e-6 * t + 1e-9:
                y = float(row["y"])
                print(f"  y = {1e3 * y:7.2f} mm: p = {float(row['p']):9.2f} Pa, "
                      f"error {100 * (float(row['p']) - exact(y, t, cv)) / P0:+6.2f} %")
    shutil.rmtree(out, ignore_errors=True)


if __name__ == "__main__":
    main()
