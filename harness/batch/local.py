"""Grading on this machine: a pool of long-lived isolated child processes fed from a queue."""

from __future__ import annotations

import queue
import threading
from pathlib import Path

from harness.batch.options import BatchError, BatchOptions
from harness.batch.process import WorkerError, WorkerProcess, take_early
from harness.batch.submissions import entry_for
from harness.batch.task import verdict


def run_local(todo, opts: BatchOptions, task_opts, record, scratch: Path) -> None:
    jobs = max(1, min(opts.jobs, len(todo)))
    tasks: queue.Queue = queue.Queue()
    for t in todo:
        tasks.put(t)
    results: queue.Queue = queue.Queue()
    # the children the command line started (cli.main), then new ones; an early one logs to a
    # temporary file, as it started before scratch existed
    workers = [
        take_early(task_opts) or WorkerProcess(task_opts, scratch / f"worker-{i}.log", name=f"worker-{i}")
        for i in range(jobs)
    ]
    stop = threading.Event()

    def loop(wp: WorkerProcess) -> None:
        failures = 0
        while not stop.is_set():
            try:
                sub, h = tasks.get_nowait()
            except queue.Empty:
                wp.quit()  # nothing left for it: its exit overlaps the other workers' last tasks
                return
            try:
                entry = entry_for(sub, False, opts.limits)
                res = wp.run(sub.student, entry, opts.timeout)
                failures = 0
            except Exception as e:
                if not isinstance(e, WorkerError):  # a harness bug: a verdict, never a lost row
                    res = {
                        "student": sub.student,
                        "notes": [],
                        "report_files": None,
                        "timings": {},
                        "result": verdict("error", "harness", f"{type(e).__name__}: {e}", task_opts),
                    }
                    results.put(("done", sub, h, res))
                    continue
                failures += 1
                res = {
                    "student": sub.student,
                    "notes": [],
                    "report_files": None,
                    "timings": {},
                    "result": verdict("error", "harness", str(e), task_opts),
                }
                if failures >= 2:  # the harness cannot start a worker: stop instead of failing everyone
                    results.put(("fatal", sub, h, res))
                    stop.set()
                    return
            results.put(("done", sub, h, res))

    threads = [threading.Thread(target=loop, args=(w,), daemon=True) for w in workers]
    for t in threads:
        t.start()
    fatal = None
    try:
        pending = len(todo)
        while pending:
            try:
                what, sub, h, res = results.get(timeout=0.5)
            except queue.Empty:
                if not any(t.is_alive() for t in threads) and results.empty():
                    break
                continue
            pending -= 1
            record(sub, h, res)
            if what == "fatal":
                fatal = res["result"]["errors"][0]["message"]
    finally:
        stop.set()
        interrupted = any(t.is_alive() for t in threads)
        for w in workers:
            if interrupted:
                w.kill()  # interrupted: end the children at once
        for t in threads:
            t.join(timeout=30)
        for w in workers:
            w.leave()  # told to quit, each finishes its GL teardown alone (0.1 s) while outputs are written
    if fatal:
        raise BatchError(fatal)
