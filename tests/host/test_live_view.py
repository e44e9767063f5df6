"""The live view's model, feeders, terminal dashboard and web server, on recordings whose
every tick is known (tests/host/live_recordings.py) and on the emulator."""

from __future__ import annotations

import io
import json
import math
import threading
import urllib.error
import urllib.request
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from rich.console import Console

from emulator_marks import emulator_url, needs_emulator
from live_recordings import FINAL_STATES, A, F, M, RUNNING, S, frames, known_ticks, r, rad, write_known_run
from syncgraph.cli.app import cli
from syncgraph.live.dashboard import Dashboard, progress_line, render
from syncgraph.live.feed import TelemetryTap, latest_order, replay, watch
from syncgraph.live.state import LiveState, ModuleState, module_state
from syncgraph.live.web import WebView
from syncgraph.proto import generated as g
from syncgraph.recording.model import from_telemetry
from syncgraph.recording.replay import replay as decode_log
from syncgraph.recording.sglog import FROM_DEVICE, TO_DEVICE
from syncgraph.topology import build_family

ESTOP = int(g.StateFlag.estop)


def recording(ticks):  # noqa: ANN001, ANN201
    return from_telemetry([t.message().encode() for t in ticks])


# ---------------------------------------------------------------- module states
@pytest.mark.parametrize("run_state,left,right,want", [
    (RUNNING, A, A, ModuleState.ARMED),
    (RUNNING, A | S, A, ModuleState.STALE),  # one leg's report is the module's report
    (RUNNING, A | S | M, A | S | M, ModuleState.MISSING),
    (RUNNING, A | F, A, ModuleState.FAILSAFE),
    (RUNNING | ESTOP, A | S, A, ModuleState.ESTOP),
    (RUNNING | ESTOP, 0, 0, ModuleState.DEACTIVATED),
    (RUNNING, A, 0, ModuleState.DEACTIVATED),
    (0, A, A, ModuleState.STOPPED),
])
def test_module_state_reads_the_flags_worst_first(run_state: int, left: int, right: int, want: ModuleState) -> None:
    assert module_state(run_state, left, right) is want


# ---------------------------------------------------------------- the state model
def test_state_shows_the_last_tick_and_counts_what_was_lost() -> None:
    ticks = known_ticks(modules=5, ticks=40, skip=(10, 11, 12))
    state = LiveState()
    assert state.feed(recording(ticks)) == 37
    last = ticks[-1]
    snap = state.snapshot()
    assert snap["tick"] == 39 and snap["modules"] == 5 and snap["run"] == ["running"]
    assert snap["r_left"] == pytest.approx(r(last.r_left)) and snap["r_right"] == pytest.approx(r(last.r_right))
    want_diff = abs(math.remainder(rad(last.psi_left) - rad(last.psi_right), 2 * math.pi))
    assert snap["psi_diff"] == pytest.approx(want_diff, abs=1e-9)
    assert [row["state"] for row in snap["module_table"]] == FINAL_STATES
    assert snap["module_table"][3]["theta_R"] == pytest.approx(rad(last.angle[7]), abs=1e-9)
    assert snap["module_table"][4]["cmp_L"] == last.cmp[8]
    assert snap["counters"]["ticks_missed"] == 3 and snap["counters"]["ticks"] == 37
    assert snap["states"] == {s: 1 for s in FINAL_STATES}
    # Radio loss: of the 4 active modules at the last tick 2 were stale (the stale and the missing one),
    # none before; the window of 40 ticks holds all 37 ticks, 36 of them with 5 active modules.
    assert snap["radio_loss"] == pytest.approx(2 / (4 + 5 * 36))
    assert len(snap["history"]["t_s"]) == 37 and snap["history"]["r_left"][-1] == pytest.approx(r(last.r_left))


def test_radio_loss_counts_only_the_window() -> None:
    ticks = known_ticks(modules=5, ticks=40)
    state = LiveState(loss_window_ticks=1)
    state.feed(recording(ticks))
    assert state.radio_loss == pytest.approx(2 / 4)


def test_a_device_reset_keeps_the_plot_time_going_forward() -> None:
    first, again = known_ticks(ticks=20), known_ticks(ticks=10)
    state = LiveState()
    state.feed(recording(first))
    state.feed(recording(again))
    t, _, _ = state.history()
    assert state.device_resets == 1 and state.ticks_missed == 0
    assert np.all(np.diff(t) >= 0) and state.tick == 9


def test_history_keeps_its_span() -> None:
    state = LiveState(history_s=1.0)
    state.feed(recording(known_ticks(ticks=40)))
    t, _, _ = state.history()
    assert t[-1] - t[0] <= 1.0 and t[-1] - t[0] > 1.0 - 0.076


def test_bad_state_arguments_are_refused() -> None:
    with pytest.raises(ValueError, match="history_s"):
        LiveState(history_s=0)


# ---------------------------------------------------------------- the telemetry tap
class ListSink:
    def __init__(self) -> None:
        self.frames: list[tuple[int, bytes]] = []
        self.notes: list[dict] = []

    def frame(self, direction: int, t_ns: int, raw: bytes) -> None:
        self.frames.append((direction, raw))

    def mark(self, t_ns: int, record: dict) -> None:
        self.notes.append(record)


def test_tap_feeds_each_telemetry_frame_and_passes_every_frame_on() -> None:
    ticks = known_ticks(modules=3, ticks=6)
    log, state, seen = ListSink(), LiveState(), []
    tap = TelemetryTap(state, lambda s: seen.append(s.tick), inner=log)
    from syncgraph.proto.framing import encode_frame

    ack = encode_frame(g.Ack(), 7)
    tap.frame(TO_DEVICE, 1, encode_frame(g.GetStats(), 7))  # our own request: not telemetry from the device
    tap.frame(FROM_DEVICE, 2, ack)
    for i, raw in enumerate(frames(ticks)):
        tap.frame(FROM_DEVICE, 10 + i, raw)
    tap.frame(FROM_DEVICE, 99, b"\x05garbage\x00")  # a damaged frame changes nothing
    tap.mark(100, {"type": "gap", "reason": "test"})
    assert seen == [0, 1, 2, 3, 4, 5, 5] and state.link_gaps == 1
    assert len(log.frames) == 2 + len(ticks) + 1 and log.notes == [{"type": "gap", "reason": "test"}]
    assert state.snapshot()["r_right"] == pytest.approx(r(ticks[-1].r_right))


def test_tap_counts_a_telemetry_payload_that_does_not_decode() -> None:
    from syncgraph.proto.framing import encode_raw_frame

    state = LiveState()
    tap = TelemetryTap(state, lambda s: None)
    tap.frame(FROM_DEVICE, 1, encode_raw_frame(g.Telemetry.ID, 0, b"\x01\x02\x03"))
    assert tap.undecodable == 1 and state.tick is None


# ---------------------------------------------------------------- the terminal dashboard
def _text(snap: dict, progress: str | None = None) -> str:
    console = Console(file=io.StringIO(), width=140, record=True, color_system=None)
    console.print(render(snap, progress))
    return console.export_text()


def test_dashboard_shows_the_numbers_of_the_last_tick() -> None:
    ticks = known_ticks(modules=5, ticks=40)
    state = LiveState(source="replay known")
    state.feed(recording(ticks))
    last = ticks[-1]
    text = _text(state.snapshot())
    assert f"r_L        {r(last.r_left):.3f}" in text and f"r_R        {r(last.r_right):.3f}" in text
    diff = state.psi_diff_rad
    assert f"|ψL−ψR|    {diff:.3f} rad ({math.degrees(diff):.1f}°)" in text
    assert "tick 39" in text and "replay known" in text and "running" in text
    assert f"radio loss {100 * state.radio_loss:5.1f}" in text and "ticks_missed 0" in text
    # The module table: the last six words of a line are module, state, θL, θR, cmpL, cmpR.
    head = next(i for i, line in enumerate(text.splitlines()) if "module state" in " ".join(line.split()))
    rows = [line.split()[-6:] for line in text.splitlines()[head + 1:head + 6]]
    for m, want in enumerate(FINAL_STATES):
        assert rows[m] == [str(m), want, f"{rad(last.angle[2 * m]):.3f}", f"{rad(last.angle[2 * m + 1]):.3f}",
                           str(last.cmp[2 * m]), str(last.cmp[2 * m + 1])], (m, rows[m])
    assert all(len(line) <= 80 for line in text.splitlines() if not line.startswith(("syncgraph", "link")))


def test_phase_circle_places_each_leg_on_the_circle() -> None:
    from syncgraph.live.dashboard import CIRCLE_COLS, CIRCLE_ROWS, phase_circle

    snap = LiveState().snapshot()
    snap.update(module_table=[{"module": 0, "state": "armed", "theta_L": 0.0, "theta_R": math.pi / 2,
                               "cmp_L": 0, "cmp_R": 0}], r_left=None, psi_left=None, r_right=None, psi_right=None)
    lines = [line.plain for line in phase_circle(snap)]
    assert len(lines) == CIRCLE_ROWS and all(len(x) == CIRCLE_COLS for x in lines)
    assert lines[CIRCLE_ROWS // 2][-1] == "L"  # angle 0: right edge, middle row
    assert lines[0][CIRCLE_COLS // 2] == "R"  # pi/2: top


def test_link_line_names_only_the_errors_that_happened() -> None:
    from syncgraph.live.dashboard import link_line

    base = {"ticks": 5, "ticks_missed": 1, "device_resets": 0, "link_gaps": 0}
    assert link_line(base) == "ticks 5, ticks_missed 1, device_resets 0, link_gaps 0"
    assert link_line(base | {"serial_errors": 0}).endswith("link_gaps 0, no serial or radio errors")
    assert link_line(base | {"serial_errors": 0, "radio_bad_tag": 3}).endswith("link_gaps 0, radio_bad_tag 3")


def test_progress_line_has_eta_and_r() -> None:
    line = progress_line("recording", 4.0, 10.0, 2.0, 0.8734, 0.12)
    assert "40%" in line and "ETA 0:00:03" in line and "r_L 0.873 r_R 0.120" in line


def test_dashboard_redraws_at_most_max_fps() -> None:
    now = [0.0]
    console = Console(file=io.StringIO(), width=140, force_terminal=True)
    state = LiveState()
    ticks = recording(known_ticks(ticks=40))
    with Dashboard(console, max_fps=8, clock=lambda: now[0]) as dash:
        for i in range(32):
            now[0] = i / 32  # 32 ticks in one second of wall clock (binary fractions: no rounding)
            state.feed(ticks, i, i + 1)
            dash.update(state)
    assert dash.draws == 8 and dash.rate_hz == pytest.approx(8.0)
    assert "tick 31 " in console.file.getvalue()  # the last tick is drawn on leaving


# ---------------------------------------------------------------- replay
def test_replay_keeps_the_pace_of_the_recording() -> None:
    ticks = known_ticks(ticks=41)
    now, slept = [0.0], []

    def sleep(s: float) -> None:
        slept.append(s)
        now[0] += s

    state, seen = LiveState(), []
    assert replay(recording(ticks), state, lambda s: seen.append(s.tick), speed=2.0, sleep=sleep,
                  clock=lambda: now[0]) == 41
    assert now[0] == pytest.approx(40 * 0.075 / 2) and seen[:-1] == list(range(41)) and state.finished
    with pytest.raises(ValueError, match="speed"):
        replay(recording(ticks), LiveState(), lambda s: None, speed=math.inf)


def test_replay_notes_the_recordings_gaps_where_they_were() -> None:
    rec = recording(known_ticks(ticks=10))
    rec.gaps = [{"after_sample": 4, "reason": "test"}]
    seen = []
    replay(rec, LiveState(), lambda s: seen.append((s.tick, s.link_gaps)), speed=0)
    assert (3, 0) in seen and (4, 1) in seen


# ---------------------------------------------------------------- the web server (the browser test is apart)
def _get(url: str) -> tuple[int, str, bytes]:
    try:
        with urllib.request.urlopen(url, timeout=5) as resp:
            return resp.status, resp.headers["Content-Type"], resp.read()
    except urllib.error.HTTPError as e:
        return e.code, e.headers["Content-Type"], e.read()


def test_web_view_serves_the_page_the_state_and_an_event_stream() -> None:
    ticks = known_ticks(modules=5, ticks=40)
    with WebView(0, max_rate_hz=0) as web:
        assert web.url.startswith("http://127.0.0.1:")
        status, kind, body = _get(web.url)
        assert status == 200 and kind.startswith("text/html") and b"EventSource(\"/events\")" in body
        assert b"http://" not in body.replace(b"http://www.w3.org/2000/svg", b"")  # nothing fetched from elsewhere
        assert _get(web.url + "nope")[0] == 404
        got: list[dict] = []
        done = threading.Event()

        def listen() -> None:
            with urllib.request.urlopen(web.url + "events", timeout=5) as resp:
                for line in resp:
                    if line.startswith(b"data: "):
                        got.append(json.loads(line[6:]))
                        if got[-1]["finished"]:
                            done.set()
                            return

        t = threading.Thread(target=listen, daemon=True)
        t.start()
        import time

        deadline = time.monotonic() + 5
        while web.stream.clients < 1 and time.monotonic() < deadline:  # the client is listening before tick 0
            time.sleep(0.01)
        rec, state = recording(ticks), LiveState(source="known")
        state.feed(rec, 0, 1)
        web.update(state)
        deadline = time.monotonic() + 5
        while web.stream.sent < 1 and time.monotonic() < deadline:  # tick 0 is on its way to the page
            time.sleep(0.01)
        replay(rec.slice(1), state, web.update, speed=0)
        assert done.wait(5), "the stream never sent the finished state"
        last = got[-1]
        assert got[0]["tick"] == 0 and got[0]["r_left"] == pytest.approx(r(ticks[0].r_left))
        assert last["tick"] == 39 and last["r_left"] == pytest.approx(r(ticks[-1].r_left))
        assert [row["state"] for row in last["module_table"]] == FINAL_STATES
        status, kind, body = _get(web.url + "state")
        assert status == 200 and json.loads(body) == last
    assert web.published == 41 and web.stream.sent >= 1


def test_web_view_answers_only_to_its_loopback_names() -> None:
    import http.client

    with WebView(0) as web:
        port = web.server.server_address[1]
        for host, want in ((f"127.0.0.1:{port}", 200), (f"localhost:{port}", 200), (f"evil.example:{port}", 403),
                           ("127.0.0.1", 403)):
            conn = http.client.HTTPConnection("127.0.0.1", port, timeout=5)
            conn.putrequest("GET", "/state", skip_host=True)
            conn.putheader("Host", host)
            conn.endheaders()
            resp = conn.getresponse()
            assert resp.status == want, host
            body = resp.read()
            conn.close()
            if want == 403:
                assert b"answers only to" in body


def test_web_view_names_a_port_it_cannot_bind() -> None:
    from syncgraph.errors import SyncgraphError

    with WebView(0) as first:
        port = int(first.url.rsplit(":", 1)[1].strip("/"))
        with pytest.raises(SyncgraphError, match=f"127.0.0.1:{port}"):
            WebView(port)


# ---------------------------------------------------------------- the command
def run(*args: str):  # noqa: ANN201
    return CliRunner().invoke(cli, list(args), catch_exceptions=False)


def test_monitor_replay_json_shows_the_recordings_last_tick(tmp_path: Path) -> None:
    ticks = write_known_run(tmp_path / "known", modules=5, ticks=40)
    res = run("monitor", "--replay", str(tmp_path / "known"), "--speed", "0", "--json")
    assert res.exit_code == 0, res.output
    d = json.loads(res.stdout)
    assert d["tick"] == 39 and d["r_left"] == pytest.approx(r(ticks[-1].r_left)) and d["finished"]
    assert [row["state"] for row in d["module_table"]] == FINAL_STATES and d["rates"]["ticks"] == 40


def test_monitor_replay_prints_the_dashboard_without_a_terminal(tmp_path: Path) -> None:
    ticks = write_known_run(tmp_path / "known", modules=5, ticks=40)
    res = run("monitor", "--replay", str(tmp_path / "known"), "--speed", "0", "--seconds", "1.0")
    assert res.exit_code == 0, res.output
    t = next(k for k in ticks if k.time_us > 0.95e6)  # the last tick inside the first second
    assert f"tick {t.tick} " in res.stdout and f"{r(t.r_left):.3f}" in res.stdout


def test_monitor_refuses_what_it_cannot_do(tmp_path: Path) -> None:
    missing = run("monitor", "--replay", str(tmp_path / "nothing"), "--json")
    assert missing.exit_code == 1 and "no recording" in json.loads(missing.stdout)["error"]
    both = run("monitor", "--replay", str(tmp_path / "x"), "--start")
    assert both.exit_code == 2 and "--replay plays a file" in both.output


@needs_emulator
def test_watch_steps_a_lockstep_emulator_tick_by_tick(emulator) -> None:  # noqa: ANN001
    dev = emulator(4)
    dev.push(build_family("phase", modules=4, k=200.0, g=80.0, total=2, positive=0))
    dev.start()
    state, ticks = LiveState(), []
    watched = watch(dev, state, lambda s: ticks.append(s.tick), seconds=0.75, speed=0)
    assert watched == pytest.approx(0.75) and state.modules == 4
    fed = [t for t in ticks if t is not None]
    assert len(set(fed)) == 10 and fed == sorted(fed)  # every tick once, in order (plus counter refreshes)
    assert state.device_counters["serial_errors"] == 0 and state.snapshot()["states"] == {"armed": 4}
    assert dev.conn.sink is None  # the session's own sink is back


@needs_emulator
def test_record_live_draws_the_dashboard_and_writes_the_same_run(tmp_path: Path) -> None:
    topo = tmp_path / "t.toml"
    assert run("topology", "phase", "--modules", "3", "--total", "2", "--positive", "0", "-o", str(topo)).exit_code == 0
    res = CliRunner().invoke(cli, ["record", "--port", emulator_url(3), "--topology", str(topo),
                                                   "--seconds", "1", "--out", str(tmp_path / "run"), "--live",
                                                   "--json"], catch_exceptions=False)
    assert res.exit_code == 0, res.stderr
    _, rec, _ = decode_log(tmp_path / "run.sglog")
    assert json.loads(res.stdout)["samples"] == len(rec)  # stdout stays JSON: the dashboard is on stderr
    assert f"tick {int(rec.tick[-1])} " in res.stderr and f"r_L        {rec.r_left[-1]:.3f}" in res.stderr
    assert "recording 1.0/1.0 s" in res.stderr


@needs_emulator
def test_progress_bar_shows_eta_and_the_current_r(emulator, monkeypatch) -> None:  # noqa: ANN001
    import syncgraph.cli.common as common

    console = Console(file=io.StringIO(), width=160, force_terminal=True, color_system=None)
    monkeypatch.setattr(common, "err", console)
    dev = emulator(3)
    dev.push(build_family("phase", modules=3, k=200.0, g=80.0, total=2, positive=0))
    dev.start()
    seen = []
    with common.progress_bar("recording", 1.0, r_of=lambda: latest_order(dev)) as bar:
        def progress(done: float, total: float) -> None:
            seen.append(latest_order(dev))  # what the bar reads, read the same way while the run goes on
            bar(done, total)

        rec = dev.run_for(1.0, progress=progress, step_s=0.5, keep_earlier=True)
    text = console.file.getvalue()
    assert seen[-1] == (pytest.approx(rec.r_left[-1]), pytest.approx(rec.r_right[-1]))
    assert f"r_L {seen[-1][0]:.3f} r_R {seen[-1][1]:.3f}" in text and "ETA" in text


@needs_emulator
def test_monitor_watches_an_emulator_it_started(tmp_path: Path) -> None:
    topo = tmp_path / "t.toml"
    assert run("topology", "phase", "--modules", "3", "--total", "2", "--positive", "0", "-o", str(topo)).exit_code == 0
    res = run("monitor", "--port", emulator_url(3), "--topology", str(topo), "--start", "--seconds", "0.75",
              "--speed", "0", "--web", "--web-port", "0", "--linger", "0", "--json")
    assert res.exit_code == 0, res.output
    d = json.loads(res.stdout)
    assert d["source"] == emulator_url(3) and d["modules"] == 3 and d["states"] == {"armed": 3}
    assert d["rates"]["ticks"] == 10 and d["counters"]["ticks_missed"] == 0 and d["run"] == ["running"]
    assert "live view at http://127.0.0.1:" in res.stderr



@needs_emulator
def test_module_states_follow_what_the_core_reports(emulator) -> None:  # noqa: ANN001
    dev = emulator(4)
    dev.push(build_family("phase", modules=4, k=200.0, g=80.0, total=2, positive=0))
    dev.start()
    state, seen = LiveState(), []
    follow = lambda s: seen.append(tuple(x.value for x in s.states))  # noqa: E731
    watch(dev, state, follow, seconds=0.5, speed=0)
    assert set(seen) == {("armed",) * 4} and state.radio_loss == 0  # the ideal radio loses nothing
    dev.deactivate(2)
    dev.sim_fault("cut_link", 1)
    seen.clear()
    watch(dev, state, follow, seconds=3.5, speed=0)  # longer than the 40-tick loss window
    # Module 1's reports stop: stale at once, missing after the coordinator's limit; module 2 is off.
    order = list(dict.fromkeys(s[1] for s in seen))
    assert order == ["stale", "missing"] and {s[2] for s in seen} == {"deactivated"}
    assert {s[0] for s in seen} == {s[3] for s in seen} == {"armed"}
    # Every tick of the window: one of the three active modules unheard (the deactivated one is not due).
    assert state.radio_loss == pytest.approx(1 / 3)
    dev.estop()
    watch(dev, state, lambda s: None, seconds=0.3, speed=0)
    assert state.snapshot()["states"] == {"estop": 3, "deactivated": 1} and state.run_flags() == ["estop"]
