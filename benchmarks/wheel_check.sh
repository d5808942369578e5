#!/usr/bin/env bash
# The wheel is self-contained: build it, check it carries the package data, install it into a fresh
# venv in /tmp and run `adtrack demo` from there with no shared data and (where `unshare -n` works,
# e.g. as root) no network at all.
#
#   bash benchmarks/wheel_check.sh            # WORK=/tmp/adtrack-wheel-check by default
#
# Needs PyPI (pip) for the build backend and the dependencies; the demo itself runs offline.
set -euo pipefail

REPO="$(cd "$(dirname "$0")/.." && pwd)"
WORK="${WORK:-/tmp/adtrack-wheel-check}"
PYTHON="${PYTHON:-python3}"
rm -rf "$WORK"
mkdir -p "$WORK"

"$PYTHON" -m pip wheel --quiet "$REPO" --no-deps -w "$WORK/wheels"
wheel=$(ls "$WORK"/wheels/adtrack-*.whl)
echo "built $(basename "$wheel") ($(du -k "$wheel" | cut -f1) KiB)"

contents="$WORK/contents.txt"
"$PYTHON" -m zipfile -l "$wheel" > "$contents"
missing=0
for member in adtrack/data/CNnorm_32768x10_float32.npy adtrack/data/COLORNAMES.md \
        adtrack/data/uav123_subsequences.json adtrack/data/first_frame_kernels.json \
        adtrack/data/kernels_haswell.zip adtrack/data/kernels_skylake-avx512.zip \
        adtrack/data/pinned_digests.json adtrack/vot.py \
        adtrack/integrations/got10k.py; do
    if grep -q "^$member " "$contents"; then
        echo "  has $member"
    else
        echo "  MISSING $member"
        missing=1
    fi
done
grep -q "adtrack-vot = adtrack.vot:main" <("$PYTHON" -m zipfile -e "$wheel" "$WORK/unpacked" >/dev/null \
    && cat "$WORK"/unpacked/adtrack-*.dist-info/entry_points.txt) && echo "  has the adtrack-vot script" \
    || { echo "  MISSING the adtrack-vot script"; missing=1; }
[[ $missing == 0 ]] || exit 1

"$PYTHON" -m venv "$WORK/venv"
"$WORK/venv/bin/pip" install --quiet "$wheel"
echo "installed into $WORK/venv"

offline=()
if unshare -n true 2>/dev/null; then
    offline=(unshare -n)  # a network namespace with only a down loopback: any download would fail
    echo "running the demo without network (unshare -n)"
else
    echo "running the demo (unshare -n is not available: network not cut off)"
fi
cd "$WORK"
# whether this machine uses the shipped kernels (exit 1 when it compiles them instead)
"$WORK/venv/bin/python" -m adtrack.kernel_bundle || true
start=$(date +%s.%N)
env -u PYTHONPATH -u ADTRACK_CN_TABLE ADTRACK_SHARED=/nonexistent NUMBA_CACHE_DIR="$WORK/numba-cache" \
    "${offline[@]}" "$WORK/venv/bin/adtrack" demo --frames "${FRAMES:-30}" --out "$WORK/demo"
echo "demo from a fresh install (empty numba cache): $(echo "$(date +%s.%N) - $start" | bc) s"
ls "$WORK/demo"
echo "wheel check passed"
