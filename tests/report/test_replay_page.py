"""A stored trial's replay page and time-series figure (``rig replay``, ``rig plot``, ``rig run --replay``).

The page is checked in a real browser: Debian's Chromium (``/usr/bin/chromium``) driven by
Playwright opens the file from disk. Without Chromium (or Playwright) these tests skip, unless
``ARQ_BENCH_REQUIRE_BROWSER=1`` (CI sets it), where they fail.
"""

from __future__ import annotations

import base64
import json
import os
import shutil
import sqlite3
from pathlib import Path

import numpy as np
import pytest

from arq_bench.campaign import ResultStore
from arq_bench.cli import main
from arq_bench.report.replay import replay_stored, scene_data, viewer_script, write_replay
from arq_bench.rigs.record import POSE_PERIOD_S, Recorder, key_times
from arq_bench.rigs.run import StoredTrial, check_reflown, fly, request_of, stored_trial
from arq_bench.rigs.scenario import load_scenario
from arq_bench.rigs.trial import run_trial

CHROMIUM = os.environ.get("ARQ_BENCH_CHROMIUM", "/usr/bin/chromium")
SHORT = ["--set", "trials.duration_s=2.5"]


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    """Two short wall trials stored by ``rig run --json``, and the page ``--replay`` wrote of the first."""
    root = tmp_path_factory.mktemp("replay")
    ws = root / "ws"
    assert main(["init", str(ws)]) == 0
    db, pages = root / "rigs.sqlite", root / "pages"
    out = root / "run.json"
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        status = main(["rig", "run", "wall_one_arm", "--project", str(ws), "--trials", "2", "--workers", "1",
                       "--no-progress", "--db", str(db), *SHORT, "--json", "--replay", str(pages),
                       "--replay-trials", "1"])
    assert status == 0
    out.write_text(buf.getvalue())
    run = json.loads(buf.getvalue())
    return {"ws": ws, "db": db, "name": run["campaign"], "run": run, "page": pages / "trial-0000.html",
            "pages": pages}


def test_rig_run_replay_writes_only_the_trials_asked_for(campaign):
    assert sorted(p.name for p in campaign["pages"].iterdir()) == ["trial-0000.html"]


def test_a_stored_trial_re_flown_from_its_request_is_the_stored_trial(campaign):
    with ResultStore(campaign["db"]) as store:
        for key in ("0000", "0001"):
            stored = stored_trial(store, campaign["name"], key)
            result, _ = fly(request_of(stored), Recorder())
            check_reflown(result, stored)  # (raises when they differ)
            assert json.loads(json.dumps(result.summary.as_dict())) == stored.summary
            assert stored.summary == next(t["summary"] for t in campaign["run"]["trials"] if t["key"] == key)


def test_a_re_flight_that_differs_from_the_stored_trial_is_refused(campaign):
    with ResultStore(campaign["db"]) as store:
        stored = stored_trial(store, campaign["name"], "0001")
    result, _ = fly(request_of(stored), Recorder())
    changed = StoredTrial(stored.key, stored.seed, stored.outcome,
                          {**stored.result, "summary": {**stored.summary, "intensity": -1.0}}, stored.params)
    with pytest.raises(Exception, match="differs from the stored trial"):
        check_reflown(result, changed)


def test_the_recording_holds_what_the_replay_shows(campaign):
    with ResultStore(campaign["db"]) as store:
        stored = stored_trial(store, campaign["name"], "0000")
    rec = fly(request_of(stored), Recorder())[0].recording
    times = key_times(rec)
    assert times["first_contact"] == stored.summary["contact_time_s"]
    assert times["detection"] == stored.summary["detection_time_s"]
    assert rec.contacts and all(rec.contacts[i][0] <= rec.contacts[i + 1][0] for i in range(len(rec.contacts) - 1))
    wall = rec.obstacles[0]["id"]
    on_wall = [c for c in rec.contacts if c[1] == wall]
    assert on_wall and max(c[9] for c in on_wall) > 1.0  # a real push, along the wall's normal (-x)
    assert all(c[6] < -0.9 for c in on_wall)
    thrusts = np.asarray(rec.rotors)[:, 1:]
    assert 0.0 < thrusts.max() <= rec.thrust_max_n and rec.thrust_cap_n <= rec.thrust_max_n
    assert len(rec.targets) >= 1 and rec.targets[0][0] >= times["detection"]
    steps = np.diff([r[0] for r in rec.truth])
    assert steps.max() <= 0.01 + 1e-9  # the body's pose at 100 Hz or more


def test_rig_plot_writes_the_figure(campaign, tmp_path):
    out = tmp_path / "trial.png"
    assert main(["rig", "plot", campaign["name"], "0000", "--db", str(campaign["db"]), "-o", str(out)]) == 0
    from matplotlib.image import imread

    img = imread(out)
    assert img.shape[0] > 500 and img.shape[1] > 500 and img[..., :3].std() > 0.05


@pytest.mark.parametrize("argv, names", [
    (["NOPE", "0000"], "no campaign 'NOPE'"),
    (["CAMPAIGN", "9999"], "no trial '9999'"),
])
@pytest.mark.parametrize("command", ["replay", "plot"])
def test_a_missing_campaign_or_trial_is_one_line_and_exit_2(campaign, tmp_path, capsys, argv, names, command):
    argv = [campaign["name"] if a == "CAMPAIGN" else a for a in argv]
    out = tmp_path / "x.out"
    status = main(["rig", command, *argv, "--db", str(campaign["db"]), "-o", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2 and len(err) == 1 and names in err[0]
    assert not out.exists()


def test_an_output_that_cannot_be_written_is_one_line_and_exit_2(campaign, tmp_path, capsys):
    blocker = tmp_path / "a-file"
    blocker.write_text("x")
    status = main(["rig", "replay", campaign["name"], "0000", "--db", str(campaign["db"]),
                   "-o", str(blocker / "trial.html")])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2 and len(err) == 1 and "a-file" in err[0]


def test_a_missing_database_is_one_line_and_exit_2_and_is_not_created(tmp_path, capsys):
    db = tmp_path / "none.sqlite"
    status = main(["rig", "replay", "x", "0000", "--db", str(db), "-o", str(tmp_path / "t.html")])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2 and len(err) == 1 and "no results database" in err[0]
    assert not db.exists()


def test_replay_stored_writes_a_self_contained_page_under_the_budget(campaign, tmp_path):
    with ResultStore(campaign["db"]) as store:
        path = replay_stored(store, campaign["name"], "0001", tmp_path / "t.html")
    text = path.read_text(encoding="utf-8")
    assert viewer_script() in text  # MeshCat's viewer inlined
    own = text.replace(viewer_script(), "")
    assert "<script src" not in own and 'src="http' not in own and 'href="http' not in own
    assert path.stat().st_size < 5e6 * 2.5 / 4.0  # (5 MB for 4 s; this trial is 2.5 s)
    with sqlite3.connect(campaign["db"]) as db:  # (replaying stores nothing)
        assert db.execute("SELECT COUNT(*) FROM trials").fetchone()[0] == 2


def test_a_four_second_trials_page_is_under_5_mb(tmp_path):
    result = run_trial(load_scenario("wall_one_arm", {"trials.duration_s": 4.0}), 7, record=True, recorder=Recorder())
    assert result.recording.end_s >= 3.99
    path = write_replay(result.recording, tmp_path / "four.html")
    assert path.stat().st_size < 5_000_000


def test_a_moving_obstacle_is_recorded_and_posed_in_the_page():
    rec = run_trial(load_scenario("passive_hit"), 3, record=False, recorder=Recorder()).recording
    assert [o["fixed"] for o in rec.obstacles] == [False]
    poses = np.asarray(rec.obstacle_poses)
    assert len(poses) > 100 and np.diff(poses[:, 0]).min() >= POSE_PERIOD_S - 1e-9
    assert np.linalg.norm(poses[-1, 2:5] - poses[0, 2:5]) > 0.1  # it swung in
    data = scene_data(rec)
    (hitter,) = data["obstacles"]
    drawn = np.frombuffer(base64.b64decode(hitter["poses"]), np.float32).reshape(-1, 3, 4)
    assert len(drawn) == len(data["t"])
    k = int(np.searchsorted(poses[:, 0], data["t"][-1]))
    np.testing.assert_allclose(drawn[-1][:, 3], poses[min(k, len(poses) - 1), 2:5], atol=1e-5)


# -- the page in a real browser ------------------------------------------------------------------
def _browser():
    required = os.environ.get("ARQ_BENCH_REQUIRE_BROWSER") == "1"
    why = None
    try:
        from playwright.sync_api import sync_playwright  # noqa: F401
    except ImportError:
        why = "playwright is not installed (pip install playwright; the test extra has it)"
    if why is None and not (Path(CHROMIUM).is_file() or shutil.which(CHROMIUM)):
        why = f"no Chromium at {CHROMIUM} (apt-get install chromium)"
    if why is not None:
        if required:
            pytest.fail(f"ARQ_BENCH_REQUIRE_BROWSER=1 and {why}")
        pytest.skip(why)


@pytest.fixture(scope="module")
def page(campaign):
    """The ``--replay`` page opened from disk in headless Chromium: the page and what it logged."""
    _browser()
    from playwright.sync_api import sync_playwright

    logged = {"console": [], "failed": []}
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox", "--use-gl=swiftshader",
                                                                    "--enable-unsafe-swiftshader"])
        try:
            pg = browser.new_page(viewport={"width": 1200, "height": 1400})
            pg.on("console", lambda m: logged["console"].append((m.type, m.text)))
            pg.on("pageerror", lambda e: logged["console"].append(("error", str(e))))
            pg.on("requestfailed", lambda r: logged["failed"].append(r.url))
            pg.on("request", lambda r: None if r.url.startswith(("file:", "data:", "blob:")) else
                  logged["failed"].append(r.url))
            pg.goto(campaign["page"].resolve().as_uri())
            pg.wait_for_function("window.arqReplay !== undefined", timeout=30000)
            yield pg, logged
        finally:
            browser.close()


def test_the_page_opens_from_disk_with_no_console_error_and_no_request_out(page):
    pg, logged = page
    assert [m for m in logged["console"] if m[0] == "error"] == []
    assert logged["failed"] == []


def test_the_robot_its_arms_and_the_obstacle_are_in_the_scene(page):
    pg, _ = page
    links = pg.evaluate("arqReplay.robotLinks()")
    assert "base" in links and {f"arm_{i}" for i in range(1, 5)} <= set(links)
    assert pg.evaluate("Object.keys(arqReplay.viewer.scene_tree.find(['obstacles']).children)") == ["wall_0_wall"]
    assert pg.evaluate("arqReplay.meshCount()") >= 10
    assert "recovered" in pg.inner_text("#outcome") or pg.inner_text("#outcome")


def test_moving_the_slider_moves_the_robot_and_the_time_cursor(page, tmp_path):
    pg, _ = page
    pg.evaluate("arqReplay.show(0)")
    before = pg.evaluate("[arqReplay.linkPosition('base'), arqReplay.linkPosition('arm_1'), arqReplay.cursorLeft()]")
    n = pg.evaluate("arqReplay.frames")
    slider = pg.locator("#slider")
    slider.fill(str(n // 2))  # (an input event, as a drag gives)
    after = pg.evaluate("[arqReplay.linkPosition('base'), arqReplay.linkPosition('arm_1'), arqReplay.cursorLeft()]")
    assert pg.evaluate("arqReplay.frame()") == n // 2
    assert np.linalg.norm(np.subtract(after[0], before[0])) > 0.5  # the approach moved it by metres
    assert after[2] != before[2] and float(after[2].rstrip("%")) > float(before[2].rstrip("%"))
    # each arm's link slides with its compression: in the contact one comes nearer the base by millimetres
    t = pg.evaluate("arqReplay.times")
    key = json.loads(pg.locator("#replay-data").text_content())["keys"]
    near = [i for i, x in enumerate(t) if key["first_contact"] <= x <= key["first_contact"] + 0.1]
    reach = pg.evaluate("""(frames) => frames.map(f => { arqReplay.show(f);
        const b = arqReplay.linkPosition('base');
        return [1, 2, 3, 4].map(i => Math.hypot(...arqReplay.linkPosition('arm_' + i).map((v, k) => v - b[k]))); })""",
                        [0, *near])
    went_in = np.max(np.asarray(reach[0]) - np.asarray(reach[1:]))
    assert 0.005 < went_in <= 0.0121  # up to the 12 mm stroke
    f = near[len(near) // 4]
    pg.evaluate(f"arqReplay.show({f})")
    assert pg.evaluate("arqReplay.frame()") == f
    path = tmp_path / "shot.png"
    pg.screenshot(path=str(path))
    from matplotlib.image import imread

    img = imread(path)[..., :3]
    assert img.std() > 0.05  # not blank
    assert img[150:900].std() > 0.03  # the 3D pane is drawn, not only the page around it


@pytest.mark.parametrize("speed", ["1", "0.25"])
def test_play_advances_time_at_the_chosen_speed(page, speed):
    pg, _ = page
    pg.click(f"button[data-speed='{speed}']")
    # The trial's time against the page's own animation clock, between two of its frames while it
    # plays (a loaded machine draws fewer frames, each advancing time by as much more). The trial
    # is 2.5 s long: on a loaded machine a few slow frames of software GL can carry it to its end
    # before the second reading, and then it is played again from the start.
    for _ in range(5):
        pg.evaluate("arqReplay.clock().playing && document.getElementById('play').click()")
        pg.evaluate("arqReplay.show(0); document.getElementById('play').click()")  # (playing, from 0)
        start = pg.evaluate("arqReplay.clock().ticks")
        pg.wait_for_function(f"arqReplay.clock().ticks >= {start + 2} || !arqReplay.clock().playing")
        first = pg.evaluate("arqReplay.clock()")
        pg.wait_for_function(f"arqReplay.clock().ticks >= {first['ticks'] + 2} || !arqReplay.clock().playing")
        second = pg.evaluate("arqReplay.clock()")
        pg.evaluate("arqReplay.clock().playing && document.getElementById('play').click()")
        if first["playing"] and second["playing"]:
            break
    else:
        pytest.fail("the trial reached its end before two frames were drawn, five times over")
    rate = (second["sim_s"] - first["sim_s"]) / ((second["tick_ms"] - first["tick_ms"]) / 1000.0)
    assert rate == pytest.approx(float(speed), rel=1e-9)


def test_the_button_plays_and_pauses_and_plays_again_from_the_start_at_the_end(page):
    # Each toggle in one evaluation, so that no animation frame runs between the click and the
    # reading (on a loaded machine one late frame can carry a playing trial to its end, after
    # which the button plays it again from the start: that is the third case).
    pg, _ = page
    toggle = """(f) => { const c = () => arqReplay.clock().playing; const b = document.getElementById('play');
        if (c()) b.click(); arqReplay.show(f); const s = [c()];
        b.click(); s.push(c(), b.textContent, arqReplay.frame());
        b.click(); s.push(c(), b.textContent); return s; }"""
    assert pg.evaluate(toggle, 0) == [False, True, "pause", 0, False, "play"]
    n = pg.evaluate("arqReplay.frames")
    assert pg.evaluate(toggle, n - 1) == [False, True, "pause", 0, False, "play"]
