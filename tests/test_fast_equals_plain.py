"""The fused steps against the plain ones they implement, on the embedded synthetic clips (no shared data).

``fast=False`` (``trackers/*_plain.py``, ``cf/scale_plain.py``) is the executable specification of
``fast=True`` (``*_fast.py``): the same boxes bit for bit, end to end, and every step on the same
state, bit for bit except where the fused step sums in another order (listed in ``ROUNDED``; those
agree to float32 rounding). The shared-sequence versions are in ``tests/test_fast_path.py``.
"""

from __future__ import annotations

import numpy as np
import pytest

import adtrack
from adtrack.cf.fourier import irfft2
from adtrack.cf.scale_plain import PlainScaleSteps
from adtrack.synthetic import make_sequence
from adtrack.trackers import adtrack_plain, bacf_plain

N_FRAMES = 16
# steps whose fused form rounds differently from numpy, with their float32 tolerance (relative to
# the largest magnitude):
# - bacf.train, adtrack.train: the fused ADMM (G/L kernels, the H step by partial transforms over the
#   filter support) sums in another order than the plain steps of adtrack.cf.admm;
# - adtrack.masked_sample: the target box's DFT by two matrix products instead of an FFT;
# - adtrack.blend: numpy's complex x complex multiply rounds differently from the kernel's separate
#   real products and sums (the kernel's bits are those of split real arithmetic, numpy's are not);
# - scale.*: the scale DFT as one fixed-order matrix product instead of an FFT, and what uses it.
ROUNDED = {"bacf.train": 2e-6, "adtrack.train": 2e-6, "adtrack.masked_sample": 2e-6, "adtrack.blend": 2e-6,
           "scale.spectrum": 2e-6, "scale.response_num": 2e-6, "scale.update": 2e-6}


def _clip(night: bool):
    seq = make_sequence(night=night, seed=3, n_frames=N_FRAMES, size=(240, 320))
    return seq.frames_in_memory, tuple(float(v) for v in seq.init_box)


def _bits(a: np.ndarray) -> bytes:
    return np.ascontiguousarray(a).tobytes()


def _check(name: str, fast, plain) -> None:
    fast = fast if isinstance(fast, tuple) else (fast,)
    plain = plain if isinstance(plain, tuple) else (plain,)
    for f, p in zip(fast, plain, strict=True):
        if p is None:
            assert f is None, name
            continue
        assert f.dtype == p.dtype and f.shape == p.shape, name
        if name in ROUNDED:
            np.testing.assert_allclose(f, p, rtol=0, atol=ROUNDED[name] * np.abs(p).max(), err_msg=name)
        else:
            assert _bits(f) == _bits(p), f"{name}: fast and plain bits differ"


@pytest.mark.parametrize("night", [False, True], ids=["day", "night"])
@pytest.mark.parametrize("name", ["bacf", "adtrack", "allday"])
def test_fast_boxes_are_the_plain_boxes_bit_for_bit(name: str, night: bool) -> None:
    frames, box = _clip(night)
    runs = []
    for fast in (True, False):
        t = adtrack.create(name, fast=fast)
        t.init(frames[0], box)
        runs.append(np.array([t.update(f) for f in frames[1:]], dtype=np.float64))
    assert np.array_equal(runs[0].view(np.uint64), runs[1].view(np.uint64))
    assert np.ptp(runs[0][:, :2], axis=0).max() > 1.0  # the target moved: the comparison is not vacuous


def _copy(v):
    return tuple(None if a is None else a.copy() for a in v) if isinstance(v, tuple) else v.copy()


@pytest.mark.parametrize("night", [False, True], ids=["day", "night"])
def test_bacf_steps_equal_the_plain_steps(night: bool) -> None:
    frames, box = _clip(night)
    t = adtrack.create("bacf")
    t.init(frames[0], box)
    plain = bacf_plain.PlainSteps(t)
    for frame in frames[1:]:
        fast = t._steps
        _check("bacf.train_sample", fast.train_sample(frame), plain.train_sample(frame))
        rf = fast.response_f(frame)
        _check("bacf.response_f", rf, plain.response_f(frame))
        response = irfft2(rf, t.use_sz)
        pf, pp = fast.peak(response, rf), plain.peak(response, rf)
        assert pf[:4] == pp[:4]
        _check("bacf.peak", pf[4], pp[4])
        xf = fast.train_sample(frame)
        _check("bacf.blend", fast.blend(t.model_xf.copy(), xf, 0.013), plain.blend(t.model_xf, xf, 0.013))
        _check("bacf.train", fast.train(t.model_xf).copy(), plain.train(t.model_xf))
        t._train()  # the fast workspace holds the plain-compared g_f again
        t.update(frame)


@pytest.mark.parametrize("night", [False, True], ids=["day", "night"])
@pytest.mark.parametrize("name", ["adtrack", "allday"])
def test_adtrack_steps_equal_the_plain_steps(name: str, night: bool) -> None:
    frames, box = _clip(night)
    t = adtrack.create(name)
    t.init(frames[0], box)
    assert t.mode == ("night" if night else "day")
    plain, scale_plain = adtrack_plain.PlainSteps(t), PlainScaleSteps(t._scale)
    for frame in frames[1:]:
        fast = t._steps
        center = t._pos + t._velocity
        xtf, xtf_m = fast.sample(frame, center)
        want = plain.sample(frame, center)
        _check("adtrack.sample", xtf, want[0])
        _check("adtrack.masked_sample", xtf_m, want[1])
        _check("adtrack.response", fast.response(xtf, xtf_m), plain.response(xtf, xtf_m))
        shift = np.array([0.03, -0.02])
        models = _copy((t._model_xf, t._model_xf_m))
        want = plain.blend(xtf, xtf_m, shift, 0.024)
        _check("adtrack.blend", _copy(fast.blend(xtf, xtf_m, shift, 0.024)), want)
        t._model_xf, t._model_xf_m = models
        _check("adtrack.train", _copy(fast.train()), plain.train())
        t._train()

        sf = t._scale
        fs, factors, pos = sf._steps, t._csf * sf.scale_factors, tuple(t._pos)
        xs = fs.sample(frame, pos, factors)
        _check("scale.sample", xs, scale_plain.sample(frame, pos, factors))
        for factor in (factors[0], factors[-1]):
            _check("scale.raw_column", fs.raw_scale_column(frame, pos, factor),
                   scale_plain.raw_scale_column(frame, pos, factor))
        _check("scale.spectrum", fs.spectrum(xs), scale_plain.spectrum(xs))
        _check("scale.response_num", fs.response_num(xs), scale_plain.response_num(xs))
        model = _copy((sf.sf_num, sf.sf_den))
        fs.update(xs)
        got = _copy((sf.sf_num, sf.sf_den))
        sf.sf_num, sf.sf_den = _copy(model)
        scale_plain.update(xs)
        _check("scale.update", got, (sf.sf_num, sf.sf_den))
        sf.sf_num, sf.sf_den = model
        t.update(frame)
