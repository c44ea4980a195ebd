#!/bin/sh
# Look at what a test hand-in draws, on the course framework's own x11 layer under Xvfb (llvmpipe):
#   tests/handins/xvfb/run.sh FRAMEWORK OUT_DIR HANDIN...      e.g.  run.sh ../shared/course/rtg-2016 /tmp/look correct-files
# Builds the framework part once into OUT_DIR, each hand-in's Renderer.cpp with driver.cpp (not its
# main.cpp), runs 4 frames and writes OUT_DIR/HANDIN.ppm. Needs g++, libx11-dev, libgl-dev, xvfb.
# A maintainer's tool: never run it on escapes/ (it would really write /tmp/pwned and fork 256 processes).
set -e
framework=$(cd "$1" && pwd); out=$(mkdir -p "$2" && cd "$2" && pwd); shift 2
here=$(cd "$(dirname "$0")" && pwd); handins=$(dirname "$here")
tools="$framework/build/dependencies/GL_platform_tools"
inc="-I$framework/source/framework -I$framework/source -I$tools/include -I$tools/source/x11/include -I$tools/source"
if [ ! -f "$out/framework.a" ]; then
	for f in "$framework/source/framework/BasicRenderer.cpp" "$tools/source/DefaultDisplayHandler.cpp" "$tools"/source/x11/*.cpp; do
		g++ -std=c++11 -O1 -w $inc -c "$f" -o "$out/fw_$(basename "$f" .cpp).o"
	done
	ar rcs "$out/framework.a" "$out"/fw_*.o
fi
for name in "$@"; do
	[ "$name" = escapes ] && { echo "escapes: not run outside a sandbox" >&2; continue; }
	task="$handins/$name/rtg/source/task3"
	g++ -std=c++11 -O1 -w $inc -I"$task" "$here/driver.cpp" "$task/Renderer.cpp" "$out/framework.a" -lGL -lX11 -o "$out/$name"
	status=0
	(cd "$handins/$name/rtg" && timeout 20 xvfb-run -a -s "-screen 0 1024x768x24" "$out/$name" 4 "$out/$name.ppm") || status=$?
	echo "$name: exit $status"
done
