"""Every hostile input of the corpus: tests/hostile_corpus.py's own and each topic module's
(tests/hostile_<topic>.py, one per class of the issue that brought them), for tests/test_hostile.py."""

from __future__ import annotations

import importlib

import hostile_corpus
from hostile_corpus import Hostile, Run, Usage

TOPICS: tuple[str, ...] = (
    "hostile_batchsafe",
    "hostile_outputs",
    "hostile_verdicts2",
    "hostile_cpplex",
    "hostile_inputs",
    "hostile_verdicts1",
    "hostile_hostglue",
    "hostile_redteam",
    "hostile_fixcpp",
    "hostile_fixcli",
    "hostile_fixrun",
)

SUBMISSIONS: list[Hostile] = list(hostile_corpus.SUBMISSIONS)
USAGE: list[Usage] = list(hostile_corpus.USAGE)
RUNS: list[Run] = []
for _name in TOPICS:
    _m = importlib.import_module(_name)
    SUBMISSIONS += getattr(_m, "SUBMISSIONS", [])
    USAGE += getattr(_m, "USAGE", [])
    RUNS += getattr(_m, "RUNS", [])


def build(folder):
    """Every hand-in of SUBMISSIONS under ``folder``; returns it."""
    folder.mkdir(parents=True, exist_ok=True)
    for h in SUBMISSIONS:
        h.make(folder)
    return folder
