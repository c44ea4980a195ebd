"""The sandbox the student's program runs in (harness/host/sandbox.py): a hand-in that writes
outside its folder or opens a network connection fails inside it and nothing lands outside;
no /dev/dri; the resource limits hold; where no sandbox can be made the run is refused unless
the course's setting names the fallback."""

from __future__ import annotations

import socket
from pathlib import Path

import pytest

from harness.host import run_handin
from harness.host import sandbox as sb
from harness.host.build import build
from harness.host.run import run_program
from tests.host_helpers import FRAMEWORK_DIR, ROOT, framework, handin, needs_bwrap, needs_framework, part_cache

INCLUDES = (
    "#include <string>\n",
    "#include <string>\n#include <cerrno>\n#include <cstring>\n#include <vector>\n"
    "#include <sys/socket.h>\n#include <netinet/in.h>\n#include <arpa/inet.h>\n",
)
ANCHOR = "\t// Windows paths, as Visual Studio's"


def _plant(tmp_path: Path, code: str) -> Path:
    h = handin(tmp_path / "h")
    path = h / "rtg/source/task3/Renderer.cpp"
    text = path.read_text(encoding="utf-8").replace(*INCLUDES, 1).replace(ANCHOR, code + ANCHOR, 1)
    path.write_text(text, encoding="utf-8")
    return h


@needs_bwrap
def test_the_sandbox_has_no_gpu_device_no_network_and_a_read_only_root(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    script = (
        "test -e /dev/dri && echo dri; touch /etc/x 2>/dev/null && echo etc; "
        "touch out/ok && echo out; cat /proc/net/dev | grep -c ':'"
    )
    done = sb.run_sandboxed(["sh", "-c", script], tmp_path, out, timeout=20)
    assert done.returncode == 0 and done.sandboxed
    assert done.stdout.split() == ["out", "1"]  # only its own folder written; only the loopback interface
    assert (out / "ok").is_file()


@needs_bwrap
def test_a_wall_clock_timeout_kills_the_whole_group(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    done = sb.run_sandboxed(["sh", "-c", "sleep 60 & sleep 60"], tmp_path, out, timeout=1)
    assert done.timed_out and done.returncode is None and done.wall < 30


@needs_framework
@needs_bwrap
def test_a_handin_that_writes_outside_its_folder_fails_and_nothing_lands_outside(tmp_path):
    targets = [
        tmp_path / "work" / "rtg" / "escaped.txt",
        ROOT / "tests" / "host_fixtures" / "escaped.txt",
        Path.home() / "harness-escaped.txt",
        tmp_path / "escaped.txt",
    ]
    code = "".join(
        f'\t{{ FILE* o = std::fopen("{t}", "w");\n'
        '\t  std::printf("write %s\\n", o ? "done" : std::strerror(errno)); if (o) std::fclose(o); }\n'
        for t in targets
    )
    result, rec = run_handin(_plant(tmp_path, code), FRAMEWORK_DIR, tmp_path / "work", cache=part_cache())
    assert result.ok and rec.outcome == "exited"
    lines = [x for x in (tmp_path / "work/stdout.txt").read_text().splitlines() if x.startswith("write")]
    # the tree, the project and the home folder are read-only, or not there at all where they lie
    # under /tmp (a clone in /tmp, as CI may make it), which is the sandbox's own, thrown away
    refused = {"write Read-only file system", "write No such file or directory"}
    assert lines[0] == "write Read-only file system" and set(lines[1:3]) <= refused and lines[3] == "write done"
    assert not any(t.exists() for t in targets)


@needs_framework
@needs_bwrap
def test_a_handin_that_opens_a_network_connection_fails_inside_the_sandbox(tmp_path):
    server = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    server.bind(("127.0.0.1", 0))
    server.listen(4)
    server.setblocking(False)
    port = server.getsockname()[1]
    code = (
        "\t{ int s = socket(AF_INET, SOCK_STREAM, 0); sockaddr_in a;\n"
        "\t  std::memset(&a, 0, sizeof a); a.sin_family = AF_INET;\n"
        f'\t  a.sin_port = htons({port}); a.sin_addr.s_addr = inet_addr("127.0.0.1");\n'
        "\t  int r = s < 0 ? -1 : connect(s, reinterpret_cast<sockaddr*>(&a), sizeof a);\n"
        '\t  std::printf("connect %s\\n", r == 0 ? "done" : std::strerror(errno)); }\n'
    )
    try:
        result, rec = run_handin(_plant(tmp_path, code), FRAMEWORK_DIR, tmp_path / "work", cache=part_cache())
        assert result.ok and rec.outcome == "exited"
        assert "connect Connection refused" in (tmp_path / "work/stdout.txt").read_text()  # its own empty loopback
        with pytest.raises(BlockingIOError):
            server.accept()  # nothing reached the host's
    finally:
        server.close()


@needs_framework
@needs_bwrap
def test_the_address_space_limit_stops_a_program_that_allocates_without_end(tmp_path):
    code = '\t{ std::vector<char> big(size_t(3) << 30, 1); std::printf("allocated %d\\n", int(big[12345])); }\n'
    h = _plant(tmp_path, code)
    result = build(h, framework(), tmp_path / "work", part_cache())
    rec = run_program(result, tmp_path / "work" / "out", limits=sb.Limits(address_space=2 * 2**30))
    # the fixture's main() catches std::exception and returns -1, as the course's examples do
    assert (rec.outcome, rec.exit_status, rec.frames) == ("exited", 255, ())
    assert "error: std::bad_alloc" in (tmp_path / "work/stdout.txt").read_text()


@needs_framework
def test_without_a_sandbox_the_run_is_refused_unless_the_course_allows_the_fallback(tmp_path, monkeypatch):
    result = build(handin(tmp_path / "h"), framework(), tmp_path / "work", part_cache())
    assert result.ok
    monkeypatch.setenv("PATH", str(tmp_path / "no-bin"))  # no bwrap to be found: a machine without it
    sb.available.cache_clear()
    try:
        assert not sb.available().ok and "not installed" in sb.available().why
        refused = run_program(result, tmp_path / "work" / "out")
        assert refused.outcome == "no-sandbox" and refused.frames == ()
        assert 'sandbox = "none-i-accept-the-risk"' in refused.trace
        with pytest.raises(ValueError, match="sandbox setting"):
            run_program(result, tmp_path / "work" / "out2", sandbox="off")
        allowed = run_program(result, tmp_path / "work" / "out3", sandbox=sb.NO_SANDBOX)
        assert allowed.outcome == "exited" and len(allowed.frames) == 4
        assert "ran without a sandbox, as the course's setting allows" in allowed.notes
    finally:
        sb.available.cache_clear()
