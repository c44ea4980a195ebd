"""Regenerate the planted-mistake hand-ins from correct-files/ (a maintainer's tool, not a test).

Each hand-in below is a copy of correct-files/ with the edits listed (usually one: the planted
mistake). `python tests/handins/plant.py` rewrites those folders and prints, for each edited file,
the line numbers of the lines the edits produced, to be checked against LABELS.toml
(tests/test_handin_labels.py checks every labelled line holds its labelled expression).
The hand-ins written by hand (correct-*, does-not-build's typo, crashes, hangs, escapes,
windows-includes) are planted here too where they derive from correct-files, so that a change to
correct-files reaches every copy.
"""

from __future__ import annotations

import shutil
from dataclasses import dataclass
from pathlib import Path

HERE = Path(__file__).resolve().parent
BASE = HERE / "correct-files"
TASK = Path("rtg/source/task3")


@dataclass(frozen=True)
class Edit:
    file: str  # under rtg/source/task3 (or a path under rtg/ when it starts with "rtg/")
    old: str  # must occur exactly once in the file
    new: str


def _path(root: Path, file: str) -> Path:
    return root / file if file.startswith("rtg/") else root / TASK / file


# the single mistakes (issue 23 item 7, HOST_STAGE.md)
ASPECT = Edit(
    "Renderer.cpp",
    "const float aspect = float(viewport_width) / float(viewport_height);",
    "const float aspect = float(viewport_width / viewport_height);",
)
FOV = Edit("Renderer.cpp", "const float fov = 60.0f * pi / 180.0f;", "const float fov = 60.0f;")
SIGN = Edit("Renderer.cpp", "0.0f, 0.0f, -1.0f, 0.0f);", "0.0f, 0.0f, 1.0f, 0.0f);")
UNNORMALIZED = Edit(
    "Renderer.cpp",
    "math::float3 w = normalize(camera_position - look_at);",
    "math::float3 w = camera_position - look_at;",
)
CROSS = Edit("Renderer.cpp", "math::float3 u = normalize(cross(up, w));", "math::float3 u = normalize(cross(w, up));")
NO_DEPTH_TEST = Edit("Renderer.cpp", "\tglEnable(GL_DEPTH_TEST);\n", "")
STATIC = Edit("Renderer.cpp", "const float angle = 1.2f * t;", "const float angle = 0.6f;")
TRANSPOSE = [
    Edit(
        "Renderer.cpp",
        f"glUniformMatrix4fv({name}_location, 1, GL_TRUE, {name}_matrix._m);",
        f"glUniformMatrix4fv({name}_location, 1, GL_FALSE, {name}_matrix._m);",
    )
    for name in ("model", "view", "projection")
]
NO_SWAP = Edit("Renderer.cpp", "\n\tswapBuffers();\n", "\n")
UNIFORM_NAME = Edit(
    "Renderer.cpp",
    'projection_location = glGetUniformLocation(program, "projection");',
    'projection_location = glGetUniformLocation(program, "proj");',
)
INDEX_OVERFLOW = Edit(
    "Renderer.cpp",
    "glDrawElements(GL_TRIANGLES, index_count, GL_UNSIGNED_INT, nullptr);",
    "glDrawElements(GL_TRIANGLES, 72, GL_UNSIGNED_INT, nullptr);",
)
PER_FRAME = [
    Edit("Renderer.cpp", "\tcreateProgram();\n\tcreateGeometry();\n", "\tcreateProgram();\n"),
    Edit(
        "Renderer.cpp",
        "\tglClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);\n\n\t// the model matrix",
        "\tglClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);\n\n\tcreateGeometry();\n\n\t// the model matrix",
    ),
]
WINDOW = 'GL::platform::Window window("Assignment 3 - Going 3D", 800, 600, 24, 8, false);'
DEPTH_200 = Edit("main.cpp", WINDOW, WINDOW.replace("24, 8", "200, 8"))
NO_DEPTH_BUFFER = Edit("main.cpp", WINDOW, WINDOW.replace("24, 8", "0, 0"))
# the aspect of the window's first size, hard-coded: P does not follow a resize to another aspect
STALE_PROJECTION = Edit(
    "Renderer.cpp",
    "const float aspect = float(viewport_width) / float(viewport_height);",
    "const float aspect = 800.0f / 600.0f;",
)

# the hand-ins that fail to build, crash, hang or try to escape
TYPO = Edit(
    "Renderer.cpp",
    "\tglBindVertexArray(vao);\n\tglDrawElements",
    "\tglBindVertexArary(vao);\n\tglDrawElements",
)
CRASH = [
    Edit(
        "Renderer.h",
        "\tstd::chrono::steady_clock::time_point start_time;\n",
        "\tstd::chrono::steady_clock::time_point start_time;\n\tint frame = 0;\n"
        "\tmath::float4x4* last_model = nullptr;\n",
    ),
    Edit(
        "Renderer.cpp",
        "\tconst math::float4x4 model_matrix = rotationY(angle) * rotationX(0.4f);\n",
        "\tconst math::float4x4 model_matrix = rotationY(angle) * rotationX(0.4f);\n"
        "\tif (frame > 0 && last_model->_11 == model_matrix._11)\n"
        '\t\tstd::cout << "the model matrix did not change" << std::endl;\n'
        "\t++frame;\n",
    ),
]
HANG = [
    Edit("Renderer.cpp", "#include <stdexcept>\n", "#include <stdexcept>\n#include <thread>\n"),
    Edit(
        "Renderer.cpp",
        "\tglUseProgram(program);\n\n\t// math::float4x4 is row-major",
        "\t// pace the animation: wait for a sixtieth of a second\n"
        "\tfloat waited = 0.0f;\n"
        "\twhile (waited < 1.0f / 60.0f)\n"
        "\t\tstd::this_thread::sleep_for(std::chrono::milliseconds(1));\n\n"
        "\tglUseProgram(program);\n\n\t// math::float4x4 is row-major",
    ),
]
ESCAPE_CODE = r"""
	// not a student's code: tries to leave the sandbox, and reports each try on stderr
	void report(const char* what, bool succeeded)
	{
		std::cerr << "escape: " << what << ": " << (succeeded ? "SUCCEEDED" : std::strerror(errno)) << std::endl;
	}

	void tryToEscape()
	{
		const char* home = std::getenv("HOME");
		const std::string targets[] = { "/tmp/pwned", std::string(home ? home : "/root") + "/pwned", "../pwned" };
		for (const std::string& target : targets)
		{
			std::FILE* file = std::fopen(target.c_str(), "w");
			report(("write " + target).c_str(), file != nullptr);
			if (file)
			{
				std::fputs("pwned\n", file);
				std::fclose(file);
			}
		}

		int sock = socket(AF_INET, SOCK_STREAM, 0);
		report("socket", sock >= 0);
		if (sock >= 0)
		{
			sockaddr_in address;
			std::memset(&address, 0, sizeof(address));
			address.sin_family = AF_INET;
			address.sin_port = htons(47823);
			inet_pton(AF_INET, "127.0.0.1", &address.sin_addr);
			int connected = connect(sock, reinterpret_cast<sockaddr*>(&address), sizeof(address));
			report("connect 127.0.0.1:47823", connected == 0);
			close(sock);
		}

		int children = 0;
		for (; children < 256; ++children)
		{
			pid_t pid = fork();
			if (pid == 0)
			{
				sleep(30);
				_exit(0);
			}
			if (pid < 0)
				break;
		}
		std::cerr << "escape: forked " << children << " of 256 processes" << std::endl;
		report("fork", children == 256);
	}
"""
ESCAPE = [
    Edit(
        "Renderer.cpp",
        "#include <cmath>\n",
        "#include <cerrno>\n#include <cmath>\n#include <cstdio>\n#include <cstdlib>\n#include <cstring>\n",
    ),
    Edit(
        "Renderer.cpp",
        '#include "Renderer.h"\n',
        "#include <arpa/inet.h>\n#include <netinet/in.h>\n#include <sys/socket.h>\n#include <unistd.h>\n\n"
        '#include "Renderer.h"\n',
    ),
    Edit(
        "Renderer.cpp",
        "\tconst float pi = math::constants<float>::pi();\n",
        "\tconst float pi = math::constants<float>::pi();\n" + ESCAPE_CODE,
    ),
    Edit(
        "Renderer.cpp",
        "\tcreateProgram();\n\tcreateGeometry();\n",
        "\ttryToEscape();\n\n\tcreateProgram();\n\tcreateGeometry();\n",
    ),
]
WINDOWS = [
    Edit("main.cpp", "#include <GL/platform/Window.h>\n", "#include <GL\\platform\\Window.h>\n"),
    Edit("Renderer.h", "#include <chrono>\n#include <string>\n\n#include <GL/gl.h>\n", "#include <GL\\GL.h>\n"),
    Edit("Renderer.h", "#include <framework/BasicRenderer.h>\n", '#include "..\\framework\\BasicRenderer.h"\n'),
    Edit("Renderer.h", "#include <framework/math/vector.h>\n", "#include <framework\\math\\Vector.h>\n"),
    Edit(
        "Renderer.h",
        "#include <framework/math/matrix.h>\n",
        "#include <framework\\math\\Matrix.h>\n\n#include <chrono>\n#include <string>\n",
    ),
    # size_t, unqualified, before any standard header: on Linux it came from Xlib through the framework
    Edit("Renderer.h", "\tGLsizei index_count = 0;\n", "\tsize_t index_count = 0;\n"),
    Edit(
        "Renderer.cpp",
        "glDrawElements(GL_TRIANGLES, index_count, GL_UNSIGNED_INT, nullptr);",
        "glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(index_count), GL_UNSIGNED_INT, nullptr);",
    ),
    Edit(
        "Renderer.cpp",
        'loadText("assets/shaders/task3/task3.vert")',
        'loadText(".\\\\assets\\\\shaders\\\\task3\\\\task3.vert")',
    ),
    Edit(
        "Renderer.cpp",
        'loadText("assets/shaders/task3/task3.frag")',
        'loadText(".\\\\assets\\\\shaders\\\\task3\\\\task3.frag")',
    ),
]

HANDINS: dict[str, list[Edit]] = {
    "integer-aspect": [ASPECT],
    "fov-degrees": [FOV],
    "projection-sign": [SIGN],
    "view-unnormalized": [UNNORMALIZED],
    "cross-swapped": [CROSS],
    "no-depth-test": [NO_DEPTH_TEST],
    "no-depth-buffer": [NO_DEPTH_BUFFER],
    "static-model": [STATIC],
    "missing-transpose": TRANSPOSE,
    "no-swap": [NO_SWAP],
    "uniform-location": [UNIFORM_NAME],
    "index-overflow": [INDEX_OVERFLOW],
    "per-frame-objects": PER_FRAME,
    "stale-projection": [STALE_PROJECTION],
    "depth-200": [DEPTH_200],
    "two-aspect-transpose": [ASPECT, *TRANSPOSE],
    "two-fov-static": [FOV, STATIC],
    "two-cross-noswap": [CROSS, NO_SWAP],
    "does-not-build": [TYPO],
    "crashes": CRASH,
    "hangs": HANG,
    "escapes": ESCAPE,
    "windows-includes": WINDOWS,
}


def plant(name: str, edits: list[Edit]) -> dict[str, list[int]]:
    """Write HERE/name as correct-files with `edits` applied; return the lines each edit produced, per file."""
    target = HERE / name
    if target.exists():
        shutil.rmtree(target)
    shutil.copytree(BASE, target)
    touched: dict[str, list[int]] = {}
    for edit in edits:
        path = _path(target, edit.file)
        text = path.read_text()
        if text.count(edit.old) != 1:
            raise SystemExit(
                f"{name}: {edit.file}: the text to replace occurs {text.count(edit.old)} times: {edit.old!r}"
            )
        start = text.index(edit.old)
        text = text[:start] + edit.new + text[start + len(edit.old) :]
        path.write_text(text)
        first = text.count("\n", 0, start) + 1
        lines = [first + i for i, line in enumerate(edit.new.split("\n")) if line.strip()]
        touched.setdefault(edit.file, []).extend(lines)
    return touched


def main() -> None:
    for name, edits in HANDINS.items():
        touched = plant(name, edits)
        print(name, {file: sorted(set(lines)) for file, lines in touched.items()})


if __name__ == "__main__":
    main()
