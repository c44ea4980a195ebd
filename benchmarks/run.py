"""Performance benchmark of the harness on this machine: `python benchmarks/run.py [--quick]`.

Prints, in one run on the same machine:

* the floor: bare moderngl (no harness code) creating a context, compiling the reference pair
  and rendering and reading back float colour and depth of every case of the suite;
* `harness check` of the reference pair on the full suite as a whole process (interpreter
  start included), with a warm reference cache and with a cold one;
* the harness's in-process time for the same check and its ratio to the floor;
* batch throughput (`harness grade --jobs 1` and `--jobs 2`, reports included, and `--jobs 2
  --no-reports`) on a generated batch of mixed passing and failing submissions, each beside its
  target (issue 15: 5 /s with reports and 8 /s without, `--jobs 2` on 2 cores), and the peak
  memory of a worker. `--only batch` grades the batch only (after one warm-up check), `--jobs`
  picks the job counts, `--batch-runs N` takes the median of N gradings per configuration.

Every timing runs in a fresh child process (so module imports, the GL context and Mesa's
shader cache are in the same state for the floor and for the harness) and is the median of
several runs. Cold-cache runs use a private HARNESS_CACHE_DIR; the repository's cache is only
read. `--json FILE` also writes the figures as JSON.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sqlite3
import statistics
import subprocess
import sys
import tempfile
import threading
import time
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SHADERS = ROOT / "shaders"
REFERENCE = SHADERS / "reference"
PY = sys.executable


# ---------------------------------------------------------------- children (fresh processes)


def child_floor() -> dict:
    """Bare moderngl: context, compile + link, every case rendered and read back (f4 colour + depth)."""
    t_start = time.perf_counter()
    os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
    import moderngl
    import numpy as np

    t_import = time.perf_counter()
    sys.path.insert(0, str(ROOT))
    from harness.scene.solids import solid
    from harness.scene.suite import load_suite  # the suite's data only: cases, cameras, models

    suite = load_suite()
    meshes_np = {name: solid(name) for name in {i.solid for c in suite.cases for i in c.instances}}
    vert = (REFERENCE / "task3.vert").read_text()
    frag = (REFERENCE / "task3.frag").read_text()

    t0 = time.perf_counter()
    ctx = moderngl.create_standalone_context(backend="egl", require=330)
    t_ctx = time.perf_counter()
    prog = ctx.program(vertex_shader=vert, fragment_shader=frag)
    t_prog = time.perf_counter()

    def mat(m):
        return np.asarray(m, dtype="f4").T.tobytes()  # row-major numpy -> GL column-major

    bufs, fbos, first_draw = {}, {}, None
    prog["diffuseColor"].value = (0.8, 0.6, 0.4)
    prog["lightColor"].value = (1.0, 1.0, 1.0)
    checksum = 0.0
    for case in suite.cases:
        W, H = case.width, case.height
        if (W, H) not in fbos:
            fbos[(W, H)] = ctx.framebuffer(
                [ctx.renderbuffer((W, H), components=4, dtype="f4")], ctx.depth_renderbuffer((W, H))
            )
        fbo = fbos[(W, H)]
        fbo.use()
        ctx.viewport = (0, 0, W, H)
        ctx.enable(moderngl.DEPTH_TEST)
        fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
        prog["view"].write(mat(case.view))
        prog["projection"].write(mat(case.projection))
        prog["lightPosition"].value = tuple(float(x) for x in case.camera.eye)
        for inst in case.instances:
            if inst.solid not in bufs:
                s = meshes_np[inst.solid]
                bufs[inst.solid] = (
                    ctx.buffer(s.positions.tobytes()),
                    ctx.buffer(s.normals.tobytes()),
                    len(s.positions),
                )
            pos, nrm, n = bufs[inst.solid]
            prog["model"].write(mat(inst.model))
            vao = ctx.vertex_array(prog, [(pos, "3f", "position"), (nrm, "3f", "normal")])
            vao.render(moderngl.TRIANGLES, vertices=n)
            vao.release()
        colour = np.frombuffer(fbo.read(components=4, dtype="f4"), np.float32).reshape(H, W, 4)
        depth = np.frombuffer(fbo.read(components=1, attachment=-1, dtype="f4"), np.float32).reshape(H, W)
        if first_draw is None:
            first_draw = time.perf_counter() - t_prog
        checksum += float(colour[..., :3].sum()) + float((depth < 1).sum())
    t_end = time.perf_counter()
    return {
        "total_s": t_end - t0,
        "context_s": t_ctx - t0,
        "compile_s": t_prog - t_ctx,
        "first_case_s": first_draw,
        "render_s": t_end - t_prog,
        "import_s": t_import - t_start,
        "cases": len(suite.cases),
        "renderer": ctx.info.get("GL_RENDERER"),
        "checksum": checksum,
    }


# failing checks timed in a worker's steady state: a vertex-stage mistake, two fragment-stage
# ones, a vertex mistake that draws nothing, and two mistakes in one fragment shader
FAILING = (
    "mutants/normals-untransformed",
    "mutants/light-position",
    "mutants/ambient",
    "mutants/matrix-order",
    "compound/ambient-specular-phong",
)
FAILING_TARGET_S = 0.5  # issue 12: a failing check with its diagnosis, steady state


def child_inproc() -> dict:
    """The harness in one process: Checker(suite).check(reference) as `harness check` runs it,
    then the same check again (a batch worker's steady state) and a failing one."""
    t_start = time.perf_counter()
    sys.path.insert(0, str(ROOT))
    from harness.judge.checker import Checker
    from harness.scene.suite import load_suite
    from harness.submission.source import ShaderSource

    t_import = time.perf_counter()
    suite = load_suite()
    v = ShaderSource.from_file(REFERENCE / "task3.vert")
    f = ShaderSource.from_file(REFERENCE / "task3.frag")
    t0 = time.perf_counter()
    checker = Checker(suite)
    r = checker.check(v, f)
    t1 = time.perf_counter()
    first = dict(r.timings)
    r2 = checker.check(v, f)
    t2 = time.perf_counter()
    out = {
        "import_s": t_import - t_start,
        "first_s": t1 - t0,
        "passed": r.passed and r2.passed,
        "first_timings": first,
        "steady_s": t2 - t1,
        "steady_timings": dict(r2.timings),
        "pyrender_imported": any(m == "pyrender" or m.startswith("pyrender.") for m in sys.modules),
    }
    failing = {}
    for name in FAILING:
        d = SHADERS / name
        mv, mf = ShaderSource.from_file(d / "task3.vert"), ShaderSource.from_file(d / "task3.frag")
        checker.check(mv, mf)  # first: the diagnosis buffers are rendered once per process
        t = time.perf_counter()
        rm = checker.check(mv, mf)
        codes = [c.diagnosis.code for c in rm.checks if c.diagnosis and not c.passed]
        failing[name] = {
            "s": time.perf_counter() - t,
            "passed": rm.passed,
            "diagnosis": codes[:1],
            "timings": dict(rm.timings),
        }
    out["failing"] = failing
    return out


def _child(mode: str, env: dict | None = None) -> dict:
    """The child's figures, and ``process_s``: its wall time as a whole process (interpreter start,
    imports and exit included), what a whole-process `harness check` is set beside."""
    t = time.perf_counter()
    p = subprocess.run(
        [PY, str(Path(__file__).resolve()), "--child", mode], capture_output=True, text=True, env=env, cwd=ROOT
    )
    wall = time.perf_counter() - t
    if p.returncode != 0:
        raise SystemExit(f"benchmark child {mode} failed:\n{p.stderr[-3000:]}")
    return dict(json.loads(p.stdout.strip().splitlines()[-1]), process_s=wall)


# ---------------------------------------------------------------- whole processes


# The driver settings the harness makes for itself (harness/__init__.py: llvmpipe on the calling
# thread, LLVM without optimization passes), given to every child, the floor's too: the floor is
# bare moderngl on the same driver, configured alike.
DRIVER = {"LP_NUM_THREADS": "0", "GALLIVM_PERF": "nopt"}


def _env(**extra) -> dict:
    env = dict(os.environ)
    for k, v in DRIVER.items():
        env.setdefault(k, v)
    env["PYTHONPATH"] = str(ROOT) + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    for k, v in extra.items():
        if v is None:
            env.pop(k, None)
        else:
            env[k] = v
    return env


def _timed(cmd: list[str], env: dict) -> tuple[float, int, str]:
    """Wall seconds and exit status of one whole process, and its output."""
    t = time.perf_counter()
    p = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True)
    return time.perf_counter() - t, p.returncode, (p.stdout + p.stderr).decode("utf-8", "replace")


def _peak_rss(cmd: list[str], env: dict) -> tuple[float, int, int]:
    """Run cmd, returning wall seconds, exit status and the peak RSS in KiB of the largest process
    of its tree (the process or any child it waited for: wait4 reports max(own, children's))."""
    t = time.perf_counter()
    p = subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    err_chunks = []
    # read stderr in a thread so a chatty child never blocks, then reap it with wait4
    th = threading.Thread(target=lambda: err_chunks.append(p.stderr.read()), daemon=True)
    th.start()
    _, status, ru = os.wait4(p.pid, 0)
    wall = time.perf_counter() - t
    th.join()
    p.returncode = os.waitstatus_to_exitcode(status)
    return wall, p.returncode, ru.ru_maxrss


def harness_check(env: dict) -> tuple[float, int, str]:
    cmd = [PY, "-m", "harness", "check", str(REFERENCE / "task3.vert"), str(REFERENCE / "task3.frag")]
    wall, rc, out = _timed(cmd, env)
    return wall, rc, out


def imports_pyrender(env: dict) -> bool:
    cmd = [
        PY,
        "-X",
        "importtime",
        "-m",
        "harness",
        "check",
        str(REFERENCE / "task3.vert"),
        str(REFERENCE / "task3.frag"),
    ]
    p = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True)
    return any(
        line.rstrip().split("|")[-1].strip().split(".")[0] == "pyrender"
        for line in p.stderr.splitlines()
        if line.startswith("import time:")
    )


# ---------------------------------------------------------------- the generated batch


def _zip(folder: Path, dest: Path) -> None:
    with zipfile.ZipFile(dest, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("rtg/src/task3/main.cpp", "// not graded\nint main() { return 0; }\n")
        for n in ("task3.vert", "task3.frag"):
            zf.write(folder / n, f"rtg/assets/shaders/task3/{n}")


def make_batch(dest: Path, n: int) -> dict[str, int]:
    """n submissions: the reference, every variant (correct, written differently) and every
    mutant (a known mistake, a compile error, ...), cycled; alternately folders and ZIPs."""
    sources = [("reference", REFERENCE)]
    sources += [(f"variant-{p.name}", p) for p in sorted((SHADERS / "variants").iterdir()) if p.is_dir()]
    sources += [(f"mutant-{p.name}", p) for p in sorted((SHADERS / "mutants").iterdir()) if p.is_dir()]
    counts = {"reference": 0, "variant": 0, "mutant": 0}
    dest.mkdir(parents=True, exist_ok=True)
    for i in range(n):
        name, folder = sources[i % len(sources)]
        sid = f"s{i:03d}-{name}"
        counts[name.split("-")[0]] += 1
        if i % 2:
            _zip(folder, dest / f"{sid}.zip")
        else:
            shutil.copytree(folder, dest / sid, ignore=shutil.ignore_patterns("meta.toml"))
    return counts


def grade(batch: Path, out: Path, jobs: int, env: dict, with_reports: bool = True) -> dict:
    shutil.rmtree(out, ignore_errors=True)
    cmd = [PY, "-m", "harness", "grade", str(batch), "--out", str(out), "--jobs", str(jobs)]
    if not with_reports:
        cmd.append("--no-reports")
    wall, rc, tree_rss = _peak_rss(cmd, env)
    n = passed = 0
    worker_rss = []
    cpu = 0.0  # the workers' own per task: a worker is not waited for (it quits alone), so its CPU is not the tree's
    with sqlite3.connect(out / "results.sqlite") as db:
        for status, timings in db.execute("SELECT status, timings_json FROM submissions"):
            n += 1
            passed += status == "passed"
            t = json.loads(timings)
            cpu += float(t.get("cpu_s") or 0.0)
            if t.get("maxrss_kb"):
                worker_rss.append(int(t["maxrss_kb"]))
    reports = sum(1 for _ in out.glob("students/*/index.html"))
    return {
        "jobs": jobs,
        "reports_on": with_reports,
        "wall_s": wall,
        "exit": rc,
        "submissions": n,
        "passed": passed,
        "per_s": n / wall,
        "cpu_s": cpu,
        "cpu_ms_per_submission": 1e3 * cpu / max(n, 1),
        "reports": reports,
        "tree_peak_rss_mib": tree_rss / 1024,
        "worker_peak_rss_mib": max(worker_rss) / 1024 if worker_rss else None,
    }


# ---------------------------------------------------------------- main


# issue 15: submissions per second of the generated batch with --jobs 2 on 2 cores
BATCH_TARGETS = {(2, True): 5.0, (2, False): 8.0}


def _batch_target(jobs: int, reports: bool) -> float | None:
    return BATCH_TARGETS.get((jobs, reports))


def median(xs):
    return statistics.median(xs) if xs else float("nan")


def single_checks(fig: dict, env: dict, runs: int, cold_runs: int, say) -> None:
    """The floor, `harness check` warm and cold, the in-process checks: into ``fig``."""
    _child("floor", env)

    floors = [_child("floor", env) for _ in range(runs)]
    floor = median([f["total_s"] for f in floors])
    fig["floor"] = {
        "total_s": floor,
        "context_s": median([f["context_s"] for f in floors]),
        "compile_s": median([f["compile_s"] for f in floors]),
        "first_case_s": median([f["first_case_s"] for f in floors]),
        "render_s": median([f["render_s"] for f in floors]),
        "import_s": median([f["import_s"] for f in floors]),
        "process_s": median([f["process_s"] for f in floors]),
        "cases": floors[0]["cases"],
        "renderer": floors[0]["renderer"],
    }
    say(f"\nrenderer: {fig['floor']['renderer']}; suite: {fig['floor']['cases']} cases")
    say(f"floor (bare moderngl, context + compile + render/readback of every case): {floor * 1e3:7.0f} ms")
    say(
        f"    context {fig['floor']['context_s'] * 1e3:.0f} ms, compile+link {fig['floor']['compile_s'] * 1e3:.0f} ms, "
        f"render+readback {fig['floor']['render_s'] * 1e3:.0f} ms "
        f"(first case {fig['floor']['first_case_s'] * 1e3:.0f} ms); "
        f"import moderngl+numpy {fig['floor']['import_s'] * 1e3:.0f} ms (not counted)"
    )
    say(
        "floor as a whole process (interpreter, imports, the suite read, the above, exit):"
        f" {fig['floor']['process_s'] * 1e3:5.0f} ms"
    )

    warm = [harness_check(env)[0] for _ in range(runs)]
    fig["check_warm_s"] = median(warm)
    say(
        f"`harness check` reference, warm cache (whole process):             {fig['check_warm_s']:7.2f} s"
        f"   (runs: {', '.join(f'{x:.2f}' for x in warm)})"
    )
    cold = []
    for _ in range(cold_runs):
        with tempfile.TemporaryDirectory(prefix="bench-cache-") as cache:
            w, rc, out = harness_check(_env(HARNESS_CACHE_DIR=cache))
            if rc != 0:
                say(out[-2000:])
                raise SystemExit("cold `harness check` failed")
            cold.append(w)
    fig["check_cold_s"] = median(cold)
    say(
        f"`harness check` reference, cold cache (whole process):             {fig['check_cold_s']:7.2f} s"
        f"   (runs: {', '.join(f'{x:.2f}' for x in cold)})"
    )
    fig["warm_check_imports_pyrender"] = imports_pyrender(env)
    say(f"warm `harness check` imports pyrender: {'yes' if fig['warm_check_imports_pyrender'] else 'no'}")

    inproc = [_child("inproc", env) for _ in range(runs)]
    first = median([r["first_s"] for r in inproc])
    steady = median([r["steady_s"] for r in inproc])
    fig["inproc"] = {
        "first_s": first,
        "steady_s": steady,
        "import_s": median([r["import_s"] for r in inproc]),
        "ratio_first": first / floor,
        "ratio_steady": steady / floor,
        "first_timings": {
            k: median([r["first_timings"].get(k, 0.0) for r in inproc]) for k in inproc[0]["first_timings"]
        },
        "steady_timings": {
            k: median([r["steady_timings"].get(k, 0.0) for r in inproc]) for k in inproc[0]["steady_timings"]
        },
        "failing": {
            k: {
                "s": median([r["failing"][k]["s"] for r in inproc]),
                "diagnosis": inproc[0]["failing"][k]["diagnosis"],
                "diagnosis_s": median([r["failing"][k]["timings"].get("diagnosis", 0.0) for r in inproc]),
                "vertex_stage_s": median([r["failing"][k]["timings"].get("vertex_stage", 0.0) for r in inproc]),
                "fragment_stage_s": median([r["failing"][k]["timings"].get("fragment_stage", 0.0) for r in inproc]),
            }
            for k in inproc[0]["failing"]
        },
        "passed": all(r["passed"] for r in inproc),
    }
    ft = fig["inproc"]["first_timings"]
    say(
        f"in-process check (context + Checker + check, warm cache):         {first * 1e3:7.0f} ms"
        f" = {first / floor:.2f} x floor"
    )
    say("    " + ", ".join(f"{k} {v * 1e3:.0f} ms" for k, v in ft.items() if k != "total"))
    say(
        f"in-process check again (batch worker steady state):               {steady * 1e3:7.0f} ms"
        f" = {steady / floor:.2f} x floor"
    )
    st = fig["inproc"]["steady_timings"]
    say(f"    of which the vertex stage (capture + identification): {st.get('vertex_stage', 0.0) * 1e3:.0f} ms")
    for k, v in fig["inproc"]["failing"].items():
        mark = "✔" if v["s"] <= FAILING_TARGET_S else "✘"
        say(
            f"    failing check {k:<34} {v['s'] * 1e3:6.0f} ms = {v['s'] / floor:.2f} x floor "
            f"(target {FAILING_TARGET_S * 1e3:.0f} ms {mark}; vertex stage {v['vertex_stage_s'] * 1e3:.0f} ms, "
            f"fragment stage {v['fragment_stage_s'] * 1e3:.0f} ms, image diagnosis {v['diagnosis_s'] * 1e3:.0f} ms) "
            f"-> {', '.join(v['diagnosis']) or '-'}"
        )


def _framework() -> Path | None:
    """The course framework (test data, never in the project): $RTG_FRAMEWORK, else
    <parent>/shared/course/rtg-2016 for a parent of the checkout."""
    if os.environ.get("RTG_FRAMEWORK"):
        return Path(os.environ["RTG_FRAMEWORK"])
    for parent in ROOT.parents:
        if (parent / "shared/course/rtg-2016/source/framework/BasicRenderer.h").is_file():
            return parent / "shared/course/rtg-2016"
    return None


def handin_figures(fig: dict, runs: int, say) -> None:
    """Issue 23's costs: the framework part cold and cached (once per framework, in the user
    cache), and a hand-in's build, run and judgement beyond today's shader check: the whole
    `harness check HANDIN --framework` against `harness check` of the same hand-in's shader
    pair, both warm (target <= 3 s on 2 cores)."""
    framework = _framework()
    if framework is None:
        say("\nhand-in: no course framework here ($RTG_FRAMEWORK or ../shared/course/rtg-2016); skipped")
        return
    from harness.host.build import framework_part
    from harness.host.framework import Framework

    fw = Framework.open(framework)
    handin = ROOT / "tests/handins/correct-files"
    glsl = handin / "rtg/assets/shaders/task3"
    with tempfile.TemporaryDirectory(prefix="bench-handin-") as tmp:
        cold, cached = [], []
        for i in range(max(1, min(runs, 3))):
            cache = Path(tmp) / f"part-{i}"
            t = time.perf_counter()
            framework_part(fw, cache)
            cold.append(time.perf_counter() - t)
            t = time.perf_counter()
            framework_part(fw, cache)
            cached.append(time.perf_counter() - t)
        env = _env(XDG_CACHE_HOME=str(Path(tmp) / "xdg"))
        whole = [PY, "-m", "harness", "check", str(handin), "--framework", str(framework), "--json"]
        shaders = [PY, "-m", "harness", "check", str(glsl / "task3.vert"), str(glsl / "task3.frag")]
        _timed(whole, env)  # warm-up: the framework part into this user cache, Mesa's cache
        _timed(shaders, env)
        t_whole, t_shaders, stages = [], [], []
        for _ in range(runs):
            wall, rc, out = _timed(whole, env)
            if rc != 0:
                say(out[-2000:])
                raise SystemExit("harness check of tests/handins/correct-files with the framework does not pass")
            t_whole.append(wall)
            stages.append(json.loads(out[out.index("{") :])["stages"]["handin"]["timings"])
            t_shaders.append(_timed(shaders, env)[0])
    beyond = median(t_whole) - median(t_shaders)
    fig["handin"] = {
        "framework_part_cold_s": round(median(cold), 3),
        "framework_part_cached_s": round(median(cached), 4),
        "check_handin_s": round(median(t_whole), 3),
        "check_shaders_s": round(median(t_shaders), 3),
        "beyond_shader_check_s": round(beyond, 3),
        "build_s": round(median([s["build_s"] for s in stages]), 3),
        "judge_s": round(median([s["judge_s"] for s in stages]), 3),
    }
    h = fig["handin"]
    say(
        f"\nhand-in (issue 23; tests/handins/correct-files over {framework.name}, median of {runs}):\n"
        f"  framework part: cold {h['framework_part_cold_s']:.2f} s, "
        f"cached {h['framework_part_cached_s'] * 1000:.1f} ms\n"
        f"  `harness check HANDIN --framework`: {h['check_handin_s']:.2f} s; its shader pair alone "
        f"{h['check_shaders_s']:.2f} s; beyond: {beyond:.2f} s (build and run {h['build_s']:.2f} s, host judgement "
        f"{h['judge_s']:.2f} s)  target <= 3 s: {'ok' if beyond <= 3 else 'MISSED'}"
    )


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer repetitions, one batch size (about a minute)")
    ap.add_argument("--runs", type=int, default=None, help="repetitions of each timing (default 5, quick 3)")
    ap.add_argument("--batch", type=int, default=50, help="submissions in the generated batch (default 50)")
    ap.add_argument("--no-batch", action="store_true", help="skip the batch throughput")
    ap.add_argument(
        "--only",
        choices=["batch", "handin"],
        help="only this part: 'batch' grades the generated batch (after one warm-up check) and skips "
        "the floor and the single checks; 'handin' the hand-in figures only (issue 23)",
    )
    ap.add_argument(
        "--jobs", default="1,2", help="--jobs values to grade the batch with, comma-separated (default 1,2)"
    )
    ap.add_argument(
        "--batch-runs", type=int, default=1, help="gradings of the batch per configuration (median; default 1)"
    )
    ap.add_argument(
        "--lp-threads",
        default=None,
        help="also grade --jobs 2 with these LP_NUM_THREADS values, comma-separated (e.g. 1,2)",
    )
    ap.add_argument("--json", metavar="FILE", help="write the figures as JSON too")
    ap.add_argument("--child", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        print(json.dumps({"floor": child_floor, "inproc": child_inproc}[args.child]()))
        return 0
    runs = args.runs or (3 if args.quick else 5)
    cold_runs = 1 if args.quick else 3
    # The harness's bytecode compiled first, as an installed wheel has it: with
    # PYTHONDONTWRITEBYTECODE set (as on this machine), every module edited since its .pyc was
    # compiled again in every process, 20-40 ms of a whole-process check.
    subprocess.run([PY, "-m", "compileall", "-q", str(ROOT / "harness")], check=True, stdout=subprocess.DEVNULL)
    env = _env()
    fig: dict = {
        "python": sys.version.split()[0],
        "cpus": os.cpu_count(),
        "lp_num_threads": os.environ.get("LP_NUM_THREADS", DRIVER["LP_NUM_THREADS"]),
        "gallivm_perf": os.environ.get("GALLIVM_PERF", DRIVER["GALLIVM_PERF"]),
    }

    def say(msg=""):
        print(msg, flush=True)

    say(
        f"shader-harness benchmark: {os.cpu_count()} CPUs, Python {fig['python']}, "
        f"LP_NUM_THREADS={fig['lp_num_threads']}, GALLIVM_PERF={fig['gallivm_perf']}, {runs} runs per timing (median)"
    )

    # warm-up: Mesa's shader disk cache and the repository's reference cache are filled once
    wall, rc, out = harness_check(env)
    if rc != 0:
        say(out[-2000:])
        raise SystemExit("harness check of the reference pair does not pass; nothing to benchmark")
    if args.only == "handin":
        handin_figures(fig, runs, say)
        if args.json:
            Path(args.json).write_text(json.dumps(fig, indent=2))
        return 0
    if args.only != "batch":
        single_checks(fig, env, runs, cold_runs, say)
        handin_figures(fig, runs, say)

    if not args.no_batch and args.only != "handin":
        with tempfile.TemporaryDirectory(prefix="bench-batch-") as tmp:
            tmp = Path(tmp)
            counts = make_batch(tmp / "subs", args.batch)
            say(
                f"\nbatch: {args.batch} submissions ({counts['reference']} reference, {counts['variant']} variants, "
                f"{counts['mutant']} mutants; folders and ZIPs), `harness grade`"
                + (f", median of {args.batch_runs} gradings each" if args.batch_runs > 1 else "")
            )
            jobs_list = [int(j) for j in args.jobs.split(",") if j.strip()]
            configs = [(jobs, None, True) for jobs in jobs_list]
            if args.lp_threads:
                configs += [(2, v.strip(), True) for v in args.lp_threads.split(",") if v.strip()]
            configs += [(jobs, None, False) for jobs in jobs_list if jobs == 2]  # the target without reports
            fig["batch"] = []
            for jobs, lp, reports in configs:
                # Mesa's shader cache (the harness keeps it in its user cache) empty at first, as
                # for a class whose programs the machine has never compiled, then kept: a rerun
                mesa = tmp / f"mesa-{jobs}-{lp}-{reports}"
                genv = _env(MESA_SHADER_CACHE_DIR=str(mesa), **({} if lp is None else {"LP_NUM_THREADS": lp}))
                out = tmp / f"out-{jobs}-{lp}-{reports}"
                for when in ("first", "rerun"):
                    tries = []
                    for _ in range(max(1, args.batch_runs)):
                        if when == "first":
                            shutil.rmtree(mesa, ignore_errors=True)
                        tries.append(grade(tmp / "subs", out, jobs, genv, reports))
                    r = sorted(tries, key=lambda t: t["wall_s"])[len(tries) // 2]
                    r["runs_wall_s"] = [t["wall_s"] for t in tries]
                    r["lp_num_threads"] = lp or fig["lp_num_threads"]
                    r["mesa_cache"] = when
                    fig["batch"].append(r)
                    worker = f"{r['worker_peak_rss_mib']:.0f} MiB" if r["worker_peak_rss_mib"] else "n/a"
                    target = _batch_target(jobs, reports)
                    verdict = ""
                    if target:
                        verdict = f" (target >= {target:g} /s: {'ok' if r['per_s'] >= target else 'MISSED'})"
                    say(
                        f"  --jobs {jobs}{'' if reports else ' --no-reports'} (LP_NUM_THREADS={r['lp_num_threads']}), "
                        f"{'Mesa cache empty' if when == 'first' else 'rerun':>16}: "
                        f"{r['wall_s']:6.1f} s, {r['per_s']:5.2f} submissions/s, "
                        f"tasks' CPU {r['cpu_s']:.1f} s = {r['cpu_ms_per_submission']:.0f} ms per submission"
                        + verdict
                        + f"; {r['passed']}/{r['submissions']} passed, {r['reports']} reports; "
                        f"peak RSS: worker {worker}, largest process {r['tree_peak_rss_mib']:.0f} MiB"
                    )

    say("\ntargets:")
    if "check_warm_s" in fig:
        ratio = fig["check_warm_s"] / fig["floor"]["process_s"]
        fig["check_warm_ratio"] = ratio
        say(
            f"  warm `harness check` <= 2 x floor (whole processes, issue 15): {fig['check_warm_s']:.2f} s = "
            f"{ratio:.2f} x {fig['floor']['process_s']:.2f} s  {'ok' if ratio <= 2 else 'MISSED'}"
        )
        say(
            f"  cold `harness check` <= 2 s (issue 15):  {fig['check_cold_s']:.2f} s  "
            f"{'ok' if fig['check_cold_s'] <= 2 else 'MISSED'}"
        )
        say(
            f"  in-process check <= 3 x floor:           {fig['inproc']['ratio_first']:.2f} x  "
            f"{'ok' if fig['inproc']['ratio_first'] <= 3 else 'MISSED'}"
        )
    for b in fig.get("batch", []):
        target = _batch_target(b["jobs"], b["reports_on"])
        if target and b["lp_num_threads"] == fig["lp_num_threads"]:
            what = ("reports included" if b["reports_on"] else "--no-reports") + (
                ", Mesa cache empty" if b["mesa_cache"] == "first" else ", rerun"
            )
            say(
                f"  batch of {args.batch}, --jobs {b['jobs']}, {what + ':':<36} {b['per_s']:5.2f} /s  "
                f"(target >= {target:g} /s) {'ok' if b['per_s'] >= target else 'MISSED'}"
            )
    if args.json:
        Path(args.json).write_text(json.dumps(fig, indent=2, default=str))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
