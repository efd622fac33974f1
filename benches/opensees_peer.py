#!/usr/bin/env python3
"""Peer comparison: one moving-force crossing of the 84 m rigid steel ribbon bridge in OpenSeesPy
and in Pontoon, run side by side; prints both mid-span peaks (they must agree within 1 %) and the
wall-time ratio per whole crossing. A bench, not a CI test.

    apt-get install -y libblas3 liblapack3          # OpenSeesPy's shared libraries
    python3 benches/opensees_peer.py                # builds target/release/pontoon, makes the venv
    (PONTOON_BIN=path uses that binary instead; PEER_RUNS=n, default 3, best of n each side)

The same model on both sides, from thesis Table 4.1 and the reference README: E = 2e11 Pa,
Iz = 0.015 m^4, 812 kg/m, width 8.13 m, water 1000 kg/m^3 (linear Winkler heave stiffness
rho_w g b per metre, added mass c_m pi rho_w (b/2)^2 with c_m = 1.2 lumped half to each node),
0.5 m elements, ends held vertically at the shores, a 50 t moving force at 30 km/h, average-
acceleration Newmark with Pontoon's time step, and the Rayleigh coefficients Pontoon fitted (5 %
on its first two vertical modes) handed to OpenSees. Pontoon runs with
`analysis.buoyancy: "linear"` (the thesis' water, which OpenSees' springs are), `"model":
"force"` and `verify_envelope: false` (one crossing). OpenSees is configured at its best, as its
users would: one `analyze(n, dt)` call with a node recorder, the symmetric `ProfileSPD` solver,
the default eigen solver. Pontoon's time includes process start-up, its quasi-static twin and
writing the full JSON result, so the ratio is conservative.
"""
import json
import os
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
VENV = os.path.join(ROOT, "target", "opensees-venv")
RUNS = int(os.environ.get("PEER_RUNS", "3"))

L, H = 84.0, 0.5
E, IZ, A, RHO_A = 2e11, 0.015, 0.103, 812.0
B, RHO_W, G, CM = 8.13, 1000.0, 9.81, 1.2
MASS_T, SPEED_KMH = 50.0, 30.0


def ensure_venv():
    py = os.path.join(VENV, "bin", "python")
    if not os.path.exists(py):
        subprocess.check_call([sys.executable, "-m", "venv", VENV])
    try:
        subprocess.check_call([py, "-c", "import openseespy.opensees"], stderr=subprocess.DEVNULL)
    except subprocess.CalledProcessError:
        subprocess.check_call([os.path.join(VENV, "bin", "pip"), "install", "--quiet", "openseespy"])
    return py


def pontoon():
    binary = os.environ.get("PONTOON_BIN")
    if not binary:
        subprocess.check_call(["cargo", "build", "--release", "--quiet", "--bin", "pontoon"], cwd=ROOT)
        binary = os.path.join(ROOT, "target", "release", "pontoon")
    req = {
        "bridge": "ribbon-84-rigid-steel",
        "vehicles": [{"model": "force", "mass_t": MASS_T}],
        "speed_kmh": SPEED_KMH,
        "analysis": {"buoyancy": "linear", "element_length_m": H, "added_mass_coefficient": CM},
        "verify_envelope": False,
    }
    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
        json.dump(req, f)
    best, out = float("inf"), None
    for _ in range(RUNS):
        t0 = time.perf_counter()
        p = subprocess.run([binary, "assess", f.name],
                           check=True, capture_output=True, text=True)
        best = min(best, time.perf_counter() - t0)
        out = json.loads(p.stdout)
    os.unlink(f.name)
    return out, best


PEER = r'''
import json, sys, time
import openseespy.opensees as ops
cfg = json.loads(sys.argv[1])
L, h, E, I, A, rhoA, b, rw, g, cm = (cfg[k] for k in "L h E I A rhoA b rw g cm".split())
dt, nsteps, v, F, aM, bK = cfg["dt"], cfg["nsteps"], cfg["v"], cfg["F"], cfg["alpha_m"], cfg["beta_k"]
best, peak = float("inf"), None
for run in range(cfg["runs"]):
    t0 = time.perf_counter()
    ops.wipe()
    ops.model("basic", "-ndm", 2, "-ndf", 3)
    n = int(round(L / h))
    k_line, m_add = rw * g * b, cm * 3.141592653589793 * rw * (b / 2) ** 2
    for i in range(n + 1):
        trib = h / 2 if i in (0, n) else h
        ops.node(i + 1, i * h, 0.0)
        ops.node(10000 + i + 1, i * h, 0.0)
        ops.fix(10000 + i + 1, 1, 1, 1)
        ops.mass(i + 1, 0.0, m_add * trib, 0.0)
    ops.fix(1, 1, 1, 0)
    ops.fix(n + 1, 1, 1, 0)
    ops.uniaxialMaterial("Elastic", 1, 1.0)
    ops.geomTransf("Linear", 1)
    for i in range(n):
        ops.element("elasticBeamColumn", i + 1, i + 1, i + 2, A, E, I, 1, "-mass", rhoA, "-cMass")
    for i in range(n + 1):
        trib = h / 2 if i in (0, n) else h
        ops.uniaxialMaterial("Elastic", 100 + i, k_line * trib)
        ops.element("zeroLength", 5000 + i, 10000 + i + 1, i + 1, "-mat", 100 + i, "-dir", 2, "-doRayleigh", 1)
    # The moving force: each node carries its linear share while the force is on an adjacent
    # element (a hat function of x = v t), as a Path time series.
    for i in range(n + 1):
        xi = i * h
        pts = [((xi - h) / v, 0.0)] if i > 0 else []
        pts.append((xi / v, 1.0))
        pts.append(((xi + h) / v, 0.0) if i < n else (xi / v + dt / 10, 0.0))
        ops.timeSeries("Path", 1000 + i, "-time", *[p[0] for p in pts], "-values", *[p[1] for p in pts])
        ops.pattern("Plain", 1000 + i, 1000 + i)
        ops.load(i + 1, 0.0, -F, 0.0)
    ops.rayleigh(aM, bK, 0.0, 0.0)
    ops.constraints("Plain"); ops.numberer("RCM"); ops.system("ProfileSPD")
    ops.test("NormDispIncr", 1e-12, 10); ops.algorithm("Linear")
    ops.integrator("Newmark", 0.5, 0.25); ops.analysis("Transient")
    mid = n // 2 + 1
    rec = cfg["recorder"]
    ops.recorder("Node", "-file", rec, "-time", "-node", mid, "-dof", 2, "disp")
    ops.analyze(nsteps, dt)
    ops.wipe()  # flushes the recorder
    best = min(best, time.perf_counter() - t0)
    w = [float(l.split()[1]) for l in open(rec) if l.strip()]
    peak = -min(w)
print(json.dumps({"peak_m": peak, "wall_s": best}))
'''


def main():
    py = ensure_venv()
    out, t_pontoon = pontoon()
    dt, steps = out["time_step_s"], out["steps"]
    p_peak = -min(out["histories"]["midspan_deflection_m"])
    cfg = {
        "L": L, "h": H, "E": E, "I": IZ, "A": A, "rhoA": RHO_A, "b": B, "rw": RHO_W, "g": G,
        "cm": CM, "dt": dt, "nsteps": steps, "v": SPEED_KMH / 3.6, "F": MASS_T * 1000 * G,
        "alpha_m": out["damping"]["alpha_m"], "beta_k": out["damping"]["beta_k"], "runs": RUNS,
        "recorder": os.path.join(tempfile.gettempdir(), "opensees-peer-mid.txt"),
    }
    r = subprocess.run([py, "-c", PEER, json.dumps(cfg)], check=True, capture_output=True, text=True)
    peer = json.loads(r.stdout.strip().splitlines()[-1])
    diff = abs(peer["peak_m"] - p_peak) / p_peak
    print(f"crossing: 50 t moving force at {SPEED_KMH} km/h, 84 m rigid steel, {steps} steps of {dt} s")
    print(f"mid-span peak: Pontoon {p_peak:.5f} m, OpenSeesPy {peer['peak_m']:.5f} m, difference {diff * 100:.2f} %")
    print(f"wall per crossing (best of {RUNS}): Pontoon {t_pontoon * 1000:.1f} ms, OpenSeesPy {peer['wall_s'] * 1000:.1f} ms, ratio {peer['wall_s'] / t_pontoon:.1f}x")
    if diff > 0.01:
        print("FAIL: the peaks differ by more than 1 %")
        sys.exit(1)


if __name__ == "__main__":
    main()
