"""``adtrack sweep`` and ``adtrack paper`` on tiny generated datasets: the numbers are the toolkit's."""

from __future__ import annotations

import json
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest

from adtrack.cli.main import main
from adtrack.errors import AdtrackError
from adtrack.evaluation.sweep import GridAxis, sweep_points
from otb_clips import write_otb

N_FRAMES = 10


@pytest.fixture(scope="module")
def night(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_otb(tmp_path_factory.mktemp("data") / "Night", night=True)


@pytest.fixture(scope="module")
def day(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_otb(tmp_path_factory.mktemp("data") / "Day", night=False, seeds=(3, 4))


def run(capfd: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    capfd.readouterr()
    code = main(list(args))
    out, err = capfd.readouterr()
    return code, out, err


def test_a_sweep_point_equals_eval_then_report(capfd, night: Path, tmp_path: Path) -> None:
    results, out = tmp_path / "sweep-results", tmp_path / "sweep"
    code, _, err = run(capfd, "sweep", str(night), "--grid", "night.psi=0.01,5", "--results", str(results),
                       "--out", str(out), "--no-progress")
    assert code == 0, err
    points = json.loads((out / "sweep.json").read_text())["points"]
    assert [p["parameters"] for p in points] == [{"night.psi": 0.01}, {"night.psi": 5.0}]
    assert points[0]["auc"] != points[1]["auc"]  # the parameter reached the tracker
    rows = (out / "sweep.csv").read_text().splitlines()
    assert rows[0] == "varied,night.psi,DP,AUC,FPS,sequences,frames,results" and len(rows) == 3
    for point in points:
        psi = point["parameters"]["night.psi"]
        folder = results / "adtrack" / f"night.psi={'0.01' if psi == 0.01 else '5'}"
        assert Path(point["results"]) == folder and (folder / "Night" / "adtrack" / "n0.txt").is_file()
        evaluated = tmp_path / f"eval-{psi}"
        code, _, err = run(capfd, "eval", str(night), "--trackers", "adtrack", "--results", str(evaluated),
                           "--set", f"adtrack.night.psi={psi}", "--no-progress")
        assert code == 0, err
        code, _, err = run(capfd, "report", str(evaluated), "--root", str(night),
                           "--out", str(tmp_path / "r"))
        assert code == 0, err
        scored = json.loads((tmp_path / "r" / "report.json").read_text())["trackers"]["adtrack"]["datasets"]
        assert (point["dp"], point["auc"]) == (scored["Night"]["dp"], scored["Night"]["auc"])
        assert point["sequences"] == scored["Night"]["sequences"] == 2
        same = np.loadtxt(evaluated / "Night" / "adtrack" / "n1.txt", delimiter=",")
        assert np.array_equal(same, np.loadtxt(folder / "Night" / "adtrack" / "n1.txt", delimiter=","))

    stamp = (results / "adtrack" / "night.psi=5" / "Night" / "adtrack" / "n0.txt").stat().st_mtime_ns
    code, _, err = run(capfd, "sweep", str(night), "--grid", "night.psi=0.01,5", "--results", str(results),
                       "--out", str(out), "--no-progress")
    assert code == 0, err  # resumed: nothing re-run
    assert (results / "adtrack" / "night.psi=5" / "Night" / "adtrack" / "n0.txt").stat().st_mtime_ns == stamp
    assert json.loads((out / "sweep.json").read_text())["points"] == points


def test_one_at_a_time_holds_the_others_at_fix_or_default_and_product_crosses() -> None:
    axes = [GridAxis("night.eta", (100.0, 200.0)), GridAxis("night.psi", (0.01, 0.02))]
    points = sweep_points("adtrack", axes, {"night.psi": 0.01, "night.eta": 200.0})
    assert [(p.varied, p.name) for p in points] == [
        ("night.eta", "night.eta=100,night.psi=0.01"), ("night.eta", "night.eta=200,night.psi=0.01"),
        ("night.psi", "night.eta=200,night.psi=0.01"), ("night.psi", "night.eta=200,night.psi=0.02")]
    assert points[0].overrides == {"night": {"eta": 100.0, "psi": 0.01}}
    around_defaults = sweep_points("adtrack", axes[:1] + [GridAxis("day.psi", (0.5,))])
    assert [p.name for p in around_defaults] == ["night.eta=100,day.psi=0.02", "night.eta=200,day.psi=0.02",
                                                 "night.eta=180,day.psi=0.5"]  # 180, 0.02: the defaults
    product = sweep_points("adtrack", axes, {"day.eta": 250.0}, mode="product")
    assert [p.name for p in product] == [f"night.eta={e},night.psi={s},day.eta=250" for e in (100, 200)
                                         for s in (0.01, 0.02)]
    with pytest.raises(AdtrackError, match="both gridded and fixed"):
        sweep_points("adtrack", axes, {"night.psi": 0.01}, mode="product")


def test_sweep_max_frames_keeps_cut_runs_apart(capfd, night: Path, tmp_path: Path) -> None:
    results = tmp_path / "res"
    code, _, err = run(capfd, "sweep", str(night), "--tracker", "adtrack_b_dark",
                       "--grid", "night.eta=100,300", "--max-frames", "4", "--results", str(results),
                       "--out", str(tmp_path / "o"), "--no-progress")
    assert code == 0, err
    result = results / "first-4-frames" / "adtrack_b_dark" / "night.eta=100" / "Night" / "adtrack_b_dark"
    assert len(np.loadtxt(result / "n0.txt", delimiter=",")) == 4
    assert not (results / "adtrack_b_dark").exists()
    assert json.loads((tmp_path / "o" / "sweep.json").read_text())["points"][0]["frames"] == 8


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["--grid", "night.eta"], "is not KEY=VALUE1,VALUE2"),
        (["--grid", "night.eta="], "is not KEY=VALUE1,VALUE2"),
        (["--grid", "night..eta=1"], "is not a parameter name"),
        (["--grid", "night.etaa=1,2"], "no parameter 'etaa'"),
        (["--grid", "nite.eta=1,2"], "no parameter 'nite'"),
        (["--grid", "night=1,2"], "is a group of parameters"),
        (["--grid", "night.eta=1,fast"], "'fast' is not a number"),
        (["--grid", "night.eta=1,,2"], "empty value"),
        (["--grid", "night.eta=1,1.0"], "lists a value twice"),
        (["--grid", "night.eta=1", "--grid", "night.eta=2"], "given twice"),
        (["--grid", "night.eta=1", "--fix", "night.psi"], "is not KEY=VALUE"),
        (["--grid", "night.eta=1", "--fix", "enhance=3"], "is not true or false"),
        (["--grid", "night.eta=1", "--tracker", "nope"], "unknown tracker 'nope'"),
        (["--grid", "night.eta=1,2", "--grid", "night.psi=1", "--fix", "night.psi=1", "--product"],
         "both gridded and fixed"),
    ],
)
def test_bad_grid_is_a_one_line_error(capfd, night: Path, tmp_path: Path, args: list[str],
                                      fragment: str) -> None:
    code, _, err = run(capfd, "sweep", str(night), *args, "--results", str(tmp_path / "r"),
                       "--out", str(tmp_path / "o"))
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and lines[0].startswith("adtrack: error: "), err
    assert fragment in lines[0], lines[0]
    assert not (tmp_path / "r").exists()


class _Links(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.images: list[str] = []
        self.links: list[str] = []

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        for name, value in attrs:
            if name == "src" and value is not None:
                self.images.append(value)
            elif name == "href" and value is not None:
                self.links.append(value)


def test_paper_writes_every_experiment_and_index_links_only_existing_files(
    capfd, day: Path, night: Path, tmp_path: Path
) -> None:
    results, out = tmp_path / "results", tmp_path / "paper"
    args = ["paper", "--day", str(day), "--night", str(night), "--trackers", "adtrack_b_day,opencv_kcf",
            "--ablation", "adtrack_b_day,adtrack_b_dark", "--sweep-grid", "night.eta=100,300",
            "--max-frames", "6", "--results", str(results), "--out", str(out), "--no-progress"]
    code, stdout, err = run(capfd, *args)
    assert code == 0, err
    assert "all-day (4 sequences of Day, Night)" in stdout

    page = _Links()
    page.feed((out / "index.html").read_text())
    assert len(page.images) == 3 * 2 + 2  # precision and success of Day, Night, all; ablation; sweep
    for ref in page.images + page.links:
        assert "://" not in ref and not ref.startswith("/"), ref  # relative, no network
        assert (out / ref).is_file(), ref
    for name in ("Day_precision.png", "Night_success.png", "all_success.png"):
        assert f"benchmarks/{name}" in page.images

    data = json.loads((out / "paper.json").read_text())
    assert set(data) >= {"all_day", "attributes", "ablation", "sweep", "decider", "report", "settings"}
    for tracker, row in data["all_day"].items():  # the all-day table is the report's "all" column
        scored = data["report"]["trackers"][tracker]["datasets"]["all"]
        assert (row["dp"], row["auc"], row["sequences"]) == (scored["dp"], scored["auc"], 4)
    assert list(data["ablation"]) == ["adtrack_b_day", "adtrack_b_dark"]
    assert data["ablation"]["adtrack_b_day"]["auc"] == data["all_day"]["adtrack_b_day"]["auc"]
    # the paper's fixes stay in force for a custom grid: psi = 0.01 while eta varies
    assert [p["parameters"] for p in data["sweep"]["points"]] == [{"night.eta": 100.0, "night.psi": 0.01},
                                                                  {"night.eta": 300.0, "night.psi": 0.01}]
    assert {p["sequences"] for p in data["sweep"]["points"]} == {2}  # the night benchmark only
    assert data["decider"]["day_first_frames"] == 2 and data["decider"]["night_first_frames"] == 2
    assert data["decider"]["success_rate"][data["decider"]["taus"].index(0.15)] == 1.0
    # the small synthetic targets are LR (< 400 px) in every sequence; nothing moves 20 px in one frame
    assert set(data["attributes"]["opencv_kcf"]) == {"LR"}
    assert data["attributes"]["opencv_kcf"]["LR"]["auc"] == data["all_day"]["opencv_kcf"]["auc"]
    assert "Not shown: VC, FM, OCC, IV" in (out / "attributes.md").read_text()
    first = results / "first-6-frames" / "Day" / "opencv_kcf" / "d3.txt"
    assert len(np.loadtxt(first, delimiter=",")) == 6 and not (results / "Day").exists()

    stamp = first.stat().st_mtime_ns
    cheap = [a for a in args if a not in ("--sweep-grid", "night.eta=100,300")]
    code, _, err = run(capfd, *cheap, "--no-sweep", "--no-ablation")
    assert code == 0, err  # reuses every result
    assert first.stat().st_mtime_ns == stamp
    page = _Links()
    page.feed((out / "index.html").read_text())
    assert all((out / ref).is_file() for ref in page.images + page.links)
    assert "Not run (--no-sweep)" in (out / "index.html").read_text()


def test_a_results_folder_recording_another_configuration_is_refused(
    capfd, night: Path, tmp_path: Path
) -> None:
    results = tmp_path / "res"
    args = ["sweep", str(night), "--tracker", "adtrack_b_dark", "--grid", "night.eta=100",
            "--max-frames", "2", "--results", str(results), "--out", str(tmp_path / "o"), "--no-progress"]
    assert run(capfd, *args)[0] == 0
    record = results / "first-2-frames" / "adtrack_b_dark" / "night.eta=100" / "config.json"
    assert json.loads(record.read_text())["overrides"] == {"night": {"eta": 100.0}}
    record.write_text(json.dumps({"tracker": "adtrack_b_dark", "overrides": {"night": {"eta": 7.0}},
                                  "max_frames": 2}))
    code, _, err = run(capfd, *args)
    assert code == 2 and "records a different configuration" in err and len(err.strip().splitlines()) == 1
