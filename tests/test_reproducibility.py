"""The same boxes on every CPU: BACF, ADTrack and AutoTrack, bit for bit, natively and on emulated CPU kinds.

Each emulated kind runs in a child process that compiles and dispatches code as that CPU would (numba
target, numpy's SIMD loops, OpenBLAS kernels, ducc0 ISA level, thread counts) and uses the software
model of Intel's rsqrtps/rcpps; its box digests must equal this process's. The first run on a machine
compiles the numba kernels for each kind (about a minute each; cached in NUMBA_CACHE_DIR after).
"""

from __future__ import annotations

import pytest

from adtrack import reproducibility

FRAMES = 20


@pytest.fixture(scope="module")
def native() -> dict[str, str]:
    return reproducibility.box_digests(n_frames=FRAMES)


def test_digests_are_stable_within_a_process(native: dict[str, str]) -> None:
    trackers = list(reproducibility.DEFAULT_TRACKERS)
    assert {"bacf", "adtrack", "autotrack"} <= set(trackers)
    keys = {f"{k}/{c}" for k in ["frames", *trackers] for c in ("day", "night")}
    assert set(native) == keys | {f"{k}/{c}/state" for k in trackers for c in ("day", "night")} | {
        "portable_math"}
    again = reproducibility.box_digests({"bacf": {}}, n_frames=FRAMES)
    assert all(again[k] == native[k] for k in again)


def test_state_digest_sees_a_rounding_level_change(native: dict[str, str]) -> None:
    # exact FHOG norms instead of the estimates: a change of a few ulps in the features changes the
    # state digest (the boxes themselves are quantised and may stay)
    from adtrack.features import sse_approx

    previous = sse_approx._MODE
    try:
        sse_approx._MODE = sse_approx.APPROX_EXACT
        exact = reproducibility.box_digests({"bacf": {}}, n_frames=FRAMES)
    finally:
        sse_approx._MODE = previous
    assert exact["bacf/day/state"] != native["bacf/day/state"]


@pytest.mark.slow
@pytest.mark.parametrize("kind", reproducibility.EMULATIONS)
def test_boxes_identical_on_emulated_cpu(kind: str, native: dict[str, str]) -> None:
    if reproducibility.emulation_env(kind) is None:
        pytest.skip(f"this host cannot emulate the {kind!r} CPU kind")
    emulated = reproducibility.run_emulated(kind, list(reproducibility.DEFAULT_TRACKERS), FRAMES)
    if kind == "avx2":  # the guarantee: every bit of every box and of the trackers' state
        assert emulated == native
    else:
        # without FMA (SSE-only x86-64) numpy's complex products and the C library's exp/cos round
        # differently in the last bit: the state may differ, the boxes must not on these clips
        assert {k: v for k, v in emulated.items() if not k.endswith("/state")} == {
            k: v for k, v in native.items() if not k.endswith("/state")}


def test_boxes_equal_the_pinned_digests_of_another_machine(native: dict[str, str]) -> None:
    # recorded once on the machine named in the file (another CPU than most that run this test):
    # the boxes are the same bits on every CPU vendor, SIMD width and thread count
    pinned = reproducibility.pinned_digests()
    assert set(pinned["exact"]) == {f"{k}/{c}" for k in ["frames", *reproducibility.DEFAULT_TRACKERS]
                                    for c in ("day", "night")} | {"portable_math"}
    assert pinned["frames"] == FRAMES
    here = native
    assert {k: here[k] for k in pinned["exact"]} == pinned["exact"]
