#!/usr/bin/env bash
# The GPU check, run on a machine that the `device` tool lends (an NVIDIA GPU, no network, no
# display): `kurv profile` and `kurv compare` on the dragon and on Sponza at 1280x960 (with
# TESTS=1, then the fast test suite), on the vendor's OpenGL through EGL. Prepare its carry folders here first
# (benchmarks/gpu/prepare.sh), then one call of the tool, from the repository root:
#
#   run(command="bash benchmarks/gpu/run.sh", carry=[".gl", ".whl"], timeout_s=420)
#
# It writes into $OUT (the folder the tool brings back): log.txt, every command's output with
# its exit status and the GL device it ran on, and one JSON per run: profile-dragon.json,
# profile-sponza.json, compare-dragon.json, compare-sponza.json. Tables for docs/performance.md:
# `python -m benchmarks.performance_tables profile-*.json`. A step that fails is logged and the
# next one runs; the script's status is the number of failed steps.
#
# Settings (environment): PYTHON (default python3), WHL (the wheels' folder, default .whl; none
# there: the packages are already installed), SIZE (1280x960), FRAMES (60 timed frames), TESTS
# (0, the default: the measurements only, which leaves a loan's 15 minutes room for a second
# call; 1: then the fast suite too, cut off at 5 minutes).
set -uo pipefail
OUT=${OUT:?set OUT to the folder the results go to}
PYTHON=${PYTHON:-python3}
WHL=${WHL:-.whl}
SIZE=${SIZE:-1280x960}
FRAMES=${FRAMES:-60}
TESTS=${TESTS:-0}
# The comparison of issue 19: curvature AO's default, its `high` preset and the default at half
# resolution against SSAO-16, HBAO 8x4 and 4x4, and GTAO high raw and with its denoiser.
EFFECTS="curvature_ao,curvature_ao[high],curvature_ao[ao_resolution=half],ssao,hbao"
EFFECTS+=",hbao[directions=4,steps=4],gtao,gtao[blur=true]"

cd "$(dirname "$0")/../.."
log=$OUT/log.txt
failed=0
run() {  # run "$@", its output into the log, and count it if it fails
    echo "== $(date -u +%T) $*" | tee -a "$log"
    "$@" 2>&1 | tee -a "$log"
    local rc=${PIPESTATUS[0]}
    echo "== rc $rc" | tee -a "$log"
    [ "$rc" -eq 0 ] || failed=$((failed + 1))
}

# glvnd's loaders (unpacked over /, as the device tool's notes say), pointed at NVIDIA's EGL.
if [ -d .gl ]; then
    for f in .gl/*.deb; do dpkg -x "$f" /; done
    ldconfig
fi
vendor=/usr/local/nvidia/share/glvnd/egl_vendor.d/10_nvidia.json
if [ -f "$vendor" ]; then export __EGL_VENDOR_LIBRARY_FILENAMES=$vendor; fi

# The packages into a folder of their own, and the repository root as the package kurv beside
# them (it is the package: pyproject.toml's package-dir).
site=$(mktemp -d)
if [ -d "$WHL" ]; then
    "$PYTHON" -m pip install -q --no-index --no-deps --no-compile --no-cache-dir \
        --target "$site" "$WHL"/*.whl 2>&1 | tee -a "$log" || exit 100
fi
ln -s "$PWD" "$site/kurv"
export PYTHONPATH=$site${PYTHONPATH:+:$PYTHONPATH} PYTHONUNBUFFERED=1
kurv() { "$PYTHON" -m kurv.tools "$@"; }

if command -v nvidia-smi >/dev/null; then run nvidia-smi --query-gpu=name,driver_version,clocks.sm,clocks.mem --format=csv; fi
run "$PYTHON" -c "from kurv.engine.render.context import create_headless_context, gl_info; print(gl_info(create_headless_context()))"
run kurv profile --size "$SIZE" --frames "$FRAMES" --warmup 5 --effects "$EFFECTS" \
    --json "$OUT/profile-dragon.json"
run kurv profile scenes/sponza.toml --size "$SIZE" --frames "$FRAMES" --warmup 5 \
    --effects "$EFFECTS" --json "$OUT/profile-sponza.json"
run kurv compare --size "$SIZE" --effects "$EFFECTS" --json "$OUT/compare-dragon.json"
run kurv compare scenes/sponza.toml --size "$SIZE" --effects "$EFFECTS" \
    --json "$OUT/compare-sponza.json"
if [ "$TESTS" = 1 ]; then
    run timeout 300 "$PYTHON" -m pytest -q -m "not slow" -p no:cacheprovider
fi
echo "== $(date -u +%T) done, $failed step(s) failed" | tee -a "$log"
exit "$failed"
