#!/usr/bin/env python3
"""Speed side by side with SPlisHSPlasH (issue 19): the same box-drop scene run by springsph and
by SPlisHSPlasH 2.19 (PyPI's pysplishsplash), alternately, three times each, for WCSPH and for
the incompressible solvers (springsph's IISPH against SPlisHSPlasH's DFSPH, both at a 0.05 %
mean density error and 4 ms steps). Prints every run's wall time and the ratios: of the
medians, and the median (and range) of the ratios of the runs that ran next to each other
(run k of SPlisHSPlasH over run k of springsph), which the machine's drift from hour to hour
moves less. `--json FILE` also writes every run's times there.

Not run by CI: it installs a wheel and takes minutes. Usage, from the repository root:

    python3 benches/peers/compare.py [--repeats 3] [--threads 2] [--stop-at 1.0]
                                     [--venv ~/.cache/springsph-peers] [--only wcsph|implicit]
                                     [--json runs.json]

It builds `target/release/springsph` with cargo first. The scene: a 30 x 30 x 30 block of water
(27,000 particles, spacing 0.05 m, support 0.1 m) in a closed 3 x 2 x 1.55 m box, as
`scenes/box-drop.toml` says; SPlisHSPlasH samples its walls as Akinci 2012 boundary particles
and uses its cubic spline kernel with the same support (4 particle radii). WCSPH: SPlisHSPlasH's
state equation with exponent 1, p = k (rho/rho0 - 1), and k = rho0 c^2 with springsph's
c = 40 m/s, is springsph's linear one. Both runs write no files: the times are those of
stepping and the run's own set-up, measured here as the wall time of each process.
"""

import argparse
import glob
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SPACING = 0.05
SOUND_SPEED = 40.0
REST_DENSITY = 1000.0


def splash_scene(method: str, stop_at: float, unit_box: Path) -> dict:
    """The SPlisHSPlasH scene of box-drop: `method` is "wcsph" or "dfsph"; `unit_box` the
    wheel's `UnitBox.obj`, scaled to the tank."""
    configuration = {
        "particleRadius": SPACING / 2,
        "gravitation": [0, -9.81, 0],
        "cflMethod": 0,
        "boundaryHandlingMethod": 0,
        "kernel": 0,
        "gradKernel": 0,
        "stopAt": stop_at,
        "enableVTKExport": False,
        "enablePartioExport": False,
        "enableRigidBodyExport": False,
        "enableStateExport": False,
    }
    if method == "wcsph":
        configuration.update(
            {
                "simulationMethod": 0,
                "timeStepSize": 0.0005,
                "WCSPH": {"stiffness": REST_DENSITY * SOUND_SPEED**2, "exponent": 1},
            }
        )
    else:
        configuration.update(
            {
                "simulationMethod": 4,
                "timeStepSize": 0.004,
                "DFSPH": {
                    "minIterations": 2,
                    "maxIterations": 100,
                    "maxError": 0.05,
                    "maxIterationsV": 100,
                    "maxErrorV": 0.1,
                    "enableDivergenceSolver": True,
                },
            }
        )
    return {
        "Configuration": configuration,
        "Materials": [
            {
                "id": "Fluid",
                "density0": REST_DENSITY,
                "viscosityMethod": 1,
                "Standard viscosity": {"viscosity": 0.01},
            }
        ],
        "RigidBodies": [
            {
                "geometryFile": str(unit_box),
                "translation": [0.0, 1.0, 0.0],
                "scale": [3.0, 2.0, 1.55],
                "isDynamic": False,
                "isWall": True,
                "mapInvert": True,
                "mapThickness": 0.0,
                "mapResolution": [30, 20, 16],
            }
        ],
        "FluidBlocks": [
            {
                "denseMode": 0,
                # SPlisHSPlasH fills a block with one particle fewer per axis than its
                # length over the spacing: one spacing more gives springsph's 30 a side.
                "start": [-1.5, 0.25, -0.75],
                "end": [0.0 + SPACING, 1.75 + SPACING, 0.75 + SPACING],
            }
        ],
    }


def ensure_splash(venv: Path) -> tuple[Path, dict]:
    """The `splash` command of a virtual environment with pysplishsplash 2.19.0, and the
    environment it runs in (its bundled GL loader preloaded: without it the import crashed on
    this project's machines)."""
    splash = venv / "bin" / "splash"
    if not splash.exists():
        subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
        subprocess.run(
            [str(venv / "bin" / "pip"), "install", "-q", "pysplishsplash==2.19.0"], check=True
        )
    loaders = glob.glob(str(venv / "lib" / "python3*" / "site-packages" / "pysplishsplash.libs" / "libGLdispatch-*.so*"))
    env = dict(os.environ)
    if loaders:
        env["LD_PRELOAD"] = loaders[0]
    return splash, env


def timed(command: list[str], env: dict, cwd: Path) -> tuple[float, str]:
    """The process's wall time (s) and what it printed."""
    start = time.perf_counter()
    result = subprocess.run(command, env=env, cwd=cwd, capture_output=True, text=True)
    elapsed = time.perf_counter() - start
    if result.returncode != 0:
        sys.exit(f"{' '.join(command)} failed ({result.returncode}):\n{result.stderr[-2000:]}")
    return elapsed, result.stdout + result.stderr


def splash_stepping(log: str) -> float:
    """SPlisHSPlasH's own sum of its time steps (s), from its closing timing report."""
    for line in log.splitlines():
        if line.startswith("Time sum: SimStep:"):
            return float(line.split(":")[2].split()[0]) / 1000.0
    sys.exit("SPlisHSPlasH printed no 'Time sum: SimStep' line")


def splash_particles(log: str) -> int:
    for line in log.splitlines():
        if line.startswith("Number of fluid particles:"):
            return int(line.split(":")[1])
    return -1


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--threads", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--stop-at", type=float, default=1.0, help="simulated seconds")
    parser.add_argument("--venv", type=Path, default=Path.home() / ".cache" / "springsph-peers")
    parser.add_argument("--only", choices=["wcsph", "implicit"])
    parser.add_argument("--json", type=Path, help="also write every run's times to this file")
    args = parser.parse_args()

    subprocess.run(["cargo", "build", "--release", "-q", "-p", "springsph"], cwd=ROOT, check=True)
    springsph = ROOT / "target" / "release" / "springsph"
    splash, splash_env = ensure_splash(args.venv)
    splash_env["OMP_NUM_THREADS"] = str(args.threads)
    # The wheel's data folder beside `splash` (splash resolves a relative scene path against
    # its Python's folder, so every path here is absolute).
    scenes = (splash.parent / "data" / "Scenes").resolve()
    work = Path(os.environ.get("TMPDIR", "/tmp")) / f"springsph-peers-{os.getpid()}"
    work.mkdir(parents=True, exist_ok=True)

    pairs = [("wcsph", "box-drop", "wcsph"), ("implicit", "box-drop-iisph", "dfsph")]
    rows = []
    for label, scene, method in pairs:
        if args.only and args.only != label:
            continue
        scene_file = scenes / f"springsph_box_drop_{method}.json"
        unit_box = splash.parent / "data" / "models" / "UnitBox.obj"
        scene_file.write_text(json.dumps(splash_scene(method, args.stop_at, unit_box), indent=1))
        ours_command = [
            str(springsph), "run", scene, "--quiet", "--force",
            "--threads", str(args.threads), "--time", str(args.stop_at),
            "--out", str(work / scene),
            "--set", "output.frames=false", "--set", "output.render.pictures=0",
        ]
        theirs_command = [
            str(splash), "--no-gui", "--stopAt", str(args.stop_at),
            "--output-dir", str(work / f"splash-{method}"), str(scene_file),
        ]
        ours, theirs = [], []
        for k in range(args.repeats):
            wall, _ = timed(ours_command, dict(os.environ), ROOT)
            summary = json.loads((work / scene / "summary.json").read_text())
            ours.append((wall, summary["wall_time_s"]))
            wall, log = timed(theirs_command, splash_env, work)
            theirs.append((wall, splash_stepping(log)))
            print(
                f"{label} run {k + 1}: springsph {ours[-1][0]:.2f} s (run loop {ours[-1][1]:.2f} s), "
                f"SPlisHSPlasH {method} {theirs[-1][0]:.2f} s (steps {theirs[-1][1]:.2f} s, "
                f"{splash_particles(log)} fluid particles)",
                flush=True,
            )
        rows.append((label, scene, method, ours, theirs, summary))

    print()
    print(
        f"{args.threads} threads, {args.stop_at} s simulated, {args.repeats} alternate runs each; "
        "process wall time (springsph's run loop / SPlisHSPlasH's summed SimStep in brackets)"
    )
    print(
        "| solvers | springsph (s) | SPlisHSPlasH (s) | ratio of medians | pairs' ratios, median (range) "
        "| springsph's mean density error at the end |"
    )
    print("|---|---:|---:|---:|---:|---:|")
    span = lambda values: f"{min(values):.2f}–{max(values):.2f}"
    for label, scene, method, ours, theirs, summary in rows:
        error = summary.get("mean_density_error")
        error = "not reported" if error is None else f"{100 * error:.3f} %"
        ratio = statistics.median(t[0] for t in theirs) / statistics.median(o[0] for o in ours)
        inner = statistics.median(t[1] for t in theirs) / statistics.median(o[1] for o in ours)
        paired = [t[0] / o[0] for o, t in zip(ours, theirs)]
        print(
            f"| `{scene}` vs {method.upper()} | {span([o[0] for o in ours])} ({span([o[1] for o in ours])}) | "
            f"{span([t[0] for t in theirs])} ({span([t[1] for t in theirs])}) | {ratio:.2f}× ({inner:.2f}×) | "
            f"{statistics.median(paired):.2f}× ({span(paired)}) | {error} |"
        )
    if args.json:
        runs = {
            scene: {
                "springsph_method": "iisph" if label == "implicit" else "wcsph",
                "splishsplash_method": method,
                "springsph_wall_s": [o[0] for o in ours],
                "springsph_run_loop_s": [o[1] for o in ours],
                "splishsplash_wall_s": [t[0] for t in theirs],
                "splishsplash_steps_s": [t[1] for t in theirs],
                "springsph_mean_density_error": summary.get("mean_density_error"),
            }
            for label, scene, method, ours, theirs, summary in rows
        }
        meta = {"threads": args.threads, "stop_at_s": args.stop_at, "repeats": args.repeats}
        args.json.write_text(json.dumps({"settings": meta, "runs": runs}, indent=1) + "\n")


if __name__ == "__main__":
    main()
