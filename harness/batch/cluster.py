"""Grading on a dask.distributed cluster: the same isolated task, each in a child of a dask worker."""

from __future__ import annotations

from harness.batch.options import BatchError, BatchOptions
from harness.batch.process import run_isolated_task
from harness.batch.submissions import entry_for
from harness.batch.task import verdict


def run_dask(todo, opts: BatchOptions, task_opts, record) -> None:
    try:
        from distributed import Client, as_completed
    except ImportError as e:  # pragma: no cover
        raise BatchError(f"--dask needs the 'distributed' package: {e}") from None
    try:
        client = Client(opts.dask, timeout=30)
    except Exception as e:
        raise BatchError(f"cannot reach the dask scheduler at {opts.dask}: {e}") from None
    try:
        futures = {}
        for sub, h in todo:
            try:
                entry = entry_for(sub, True, opts.limits)
            except Exception as e:  # a harness bug with this one submission: its row, not the batch
                msg = f"the submission could not be prepared for the cluster: {type(e).__name__}: {e}"
                res = {"student": sub.student, "notes": [], "report_files": None, "timings": {}}
                record(sub, h, {**res, "result": verdict("error", "harness", msg, task_opts)})
                continue
            f = client.submit(
                run_isolated_task,
                sub.student,
                entry,
                task_opts,
                opts.timeout,
                key=f"grade-{sub.student}-{h[:12]}",
                pure=False,
            )
            futures[f] = (sub, h)
        for f in as_completed(list(futures)):
            sub, h = futures[f]
            try:
                res = f.result()
            except Exception as e:  # the dask worker died or the task raised
                res = {
                    "student": sub.student,
                    "notes": [],
                    "report_files": None,
                    "timings": {},
                    "result": verdict(
                        "crashed", "crashed", f"the dask task failed: {type(e).__name__}: {e}", task_opts
                    ),
                }
            record(sub, h, res)
    finally:
        client.close()
