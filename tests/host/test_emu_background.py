"""Background emulators that keep their state: `syncgraph emu start|list|stop` and emu://NAME.

Each test gets its own state root ($SYNCGRAPH_EMU_STATE) and stops what it started.
"""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
from click.testing import CliRunner

from emulator_marks import IDEAL, needs_emulator
from syncgraph.cli.app import cli
from syncgraph.link import emu_server
from syncgraph.session.device import connect
from syncgraph.topology.build import build_family

pytestmark = needs_emulator
IDEAL_WORDS = [w for kv in IDEAL.split("&") for w in ("--" + kv.split("=")[0], kv.split("=")[1])]
"""The ideal emulator's options as command-line words (``--plant ideal`` …)."""


def _words(modules: int) -> list[str]:
    return ["--modules", str(modules), *IDEAL_WORDS]


def run(*args: str):  # noqa: ANN201
    return CliRunner().invoke(cli, list(args), catch_exceptions=False)


@pytest.fixture(autouse=True)
def state_root(tmp_path: Path, monkeypatch) -> Path:  # noqa: ANN001
    root = tmp_path / "emu-state"
    monkeypatch.setenv(emu_server.STATE_ENV, str(root))
    yield root
    for s in emu_server.list_emulators()[0]:
        emu_server.stop(s.name)


def _pid(root: Path, name: str) -> int:
    return int(json.loads((root / name / "state.json").read_text())["pid"])


def test_start_push_start_run_info_and_stop_share_one_emulator(tmp_path: Path, state_root: Path) -> None:
    r = run("emu", "start", "--name", "bench", *_words(3), "--json")
    assert r.exit_code == 0, r.output
    started = json.loads(r.stdout)
    assert started["modules"] == 3 and started["url"] == "emu://bench" and started["startup_s"] < 5
    # Before any table the module count is the emulator's own: info and calibrate know it.
    info = json.loads(run("info", "--port", "emu://bench", "--json").stdout)
    assert info["modules"] == 3 and info["table_modules"] == 0 and info["emulator_modules"] == 3
    topo = tmp_path / "t.toml"
    topo.write_text(build_family("complete", modules=3, k=150.0).to_toml())
    assert run("push", str(topo), "--port", "emu://bench").exit_code == 0
    assert run("start", "--port", "emu://bench").exit_code == 0
    # A later command finds the table and the run state the earlier ones left.
    r = run("record", "--port", "emu://bench", "--seconds", "1.5", "--no-start", "--out", str(tmp_path / "r"),
            "--json")
    assert r.exit_code == 0, r.output
    rec = json.loads(r.stdout)
    assert rec["samples"] == 20  # 1.5 s at 75 ms: the device was already running when record connected
    meta = json.loads((tmp_path / "r.json").read_text())
    assert meta["device"]["table_modules"] == 3
    info = json.loads(run("info", "--port", "emu://bench", "--json").stdout)
    assert info["stats"]["tables_applied"] == 1 and info["stats"]["ticks"] >= 20
    listed = json.loads(run("emu", "list", "--json").stdout)
    assert [e["name"] for e in listed["emulators"]] == ["bench"]
    pid = _pid(state_root, "bench")
    r = run("emu", "stop", "bench", "--json")
    assert json.loads(r.stdout) == {"stopped": ["bench"], "already_gone": []}
    assert not (state_root / "bench").exists() and not _running(pid)
    r = run("info", "--port", "emu://bench")
    assert r.exit_code == 1 and "no background emulator named 'bench'" in r.output


def _running(pid: int) -> bool:
    try:
        os.waitpid(pid, os.WNOHANG)
    except ChildProcessError:
        pass
    return Path(f"/proc/{pid}").exists() and "Z" not in Path(f"/proc/{pid}/stat").read_text().split(") ")[1][:1]


def test_it_outlives_the_command_that_started_it_and_the_api_reaches_it(state_root: Path) -> None:
    env = dict(os.environ)
    subprocess.run([sys.executable, "-m", "syncgraph", "emu", "start", *_words(2)], check=True, env=env,
                   capture_output=True, timeout=60)
    with connect("emu://default") as dev:
        dev.push(build_family("complete", modules=2, k=100.0))
        dev.start()
        dev.run_for(0.75)
    with connect("emu://default") as dev:
        assert dev.active_table_hash() == build_family("complete", modules=2, k=100.0).table_hash()
        assert dev.stats()["ticks"] >= 10


def test_a_duplicate_name_is_refused_and_the_first_keeps_running(state_root: Path) -> None:
    assert run("emu", "start", "--name", "a", *_words(2)).exit_code == 0
    pid = _pid(state_root, "a")
    r = run("emu", "start", "--name", "a", *_words(4))
    assert r.exit_code == 1 and "an emulator named 'a' is already running" in r.output
    assert f"pid {pid}" in r.output and "syncgraph emu stop a" in r.output
    assert _running(pid) and _pid(state_root, "a") == pid


def test_a_bad_option_shows_the_emulators_own_first_error_line(state_root: Path) -> None:
    r = run("emu", "start", "--name", "bad", "--modulez", "9", "--json")
    assert r.exit_code == 2
    assert json.loads(r.stdout)["error"] == "syncgraph-emu refused its options: unknown option '--modulez' (see --help)"
    assert not (state_root / "bad").exists()
    # The one-shot URL says the same, not "device lost".
    r = run("info", "--port", "emu://?modulez=9")
    assert r.exit_code == 1 and "the emulator refused its options: unknown option '--modulez'" in r.output
    assert "device lost" not in r.output
    r = run("emu", "start", "--tcp", "5000", "--modules", "2")
    assert r.exit_code == 1 and "always serves TCP on 127.0.0.1" in r.output


def test_a_stale_entry_is_detected_cleaned_and_its_name_reused(state_root: Path) -> None:
    assert run("emu", "start", "--name", "gone", *_words(2)).exit_code == 0
    pid = _pid(state_root, "gone")
    os.kill(pid, signal.SIGKILL)  # a crash, a reboot: the state file stays behind
    deadline = time.monotonic() + 5
    while _running(pid) and time.monotonic() < deadline:
        time.sleep(0.01)
    r = run("info", "--port", "emu://gone")
    assert r.exit_code == 1 and "is no longer running" in r.output and "stale state was removed" in r.output
    assert not (state_root / "gone").exists()
    # The same again, found by `emu list`, then by `emu start` of the same name.
    assert run("emu", "start", "--name", "gone", *_words(2)).exit_code == 0
    os.kill(_pid(state_root, "gone"), signal.SIGKILL)
    time.sleep(0.2)
    listed = json.loads(run("emu", "list", "--json").stdout)
    assert listed == {"emulators": [], "stale_removed": ["gone"]}
    assert run("emu", "start", "--name", "gone", *_words(2)).exit_code == 0
    other = _pid(state_root, "gone")
    try:  # the pid now names a process started at another time: a reused pid, not ours
        (state_root / "gone" / "state.json").write_text(
            (state_root / "gone" / "state.json").read_text().replace('"proc_start": "', '"proc_start": "1'))
        r = run("emu", "start", "--name", "gone", *_words(2), "--json")
        assert r.exit_code == 0 and json.loads(r.stdout)["replaced_stale"] is True
        assert _running(other), "a process that is not ours is never signalled"
    finally:
        os.kill(other, signal.SIGKILL)


def test_names_and_urls_are_checked() -> None:
    r = run("emu", "start", "--name", "Bad_Name", "--modules", "2")
    assert r.exit_code == 1 and "bad emulator name 'Bad_Name'" in r.output
    r = run("info", "--port", "emu://x?modules=3")
    assert r.exit_code == 1 and "keeps the options it was started with" in r.output
    r = run("emu", "stop")
    assert r.exit_code == 2 and "give either NAME or --all" in r.output


def test_a_second_client_is_told_the_emulator_is_busy(state_root: Path) -> None:
    assert run("emu", "start", "--name", "one", *_words(2)).exit_code == 0
    port = int(json.loads((state_root / "one" / "state.json").read_text())["port"])
    with socket.create_connection(("127.0.0.1", port)):  # another program holds the emulator's one slot
        time.sleep(0.2)
        r = run("info", "--port", "emu://one")
    assert r.exit_code == 1 and "port busy: emu://one is used by another program" in r.output
    assert "serving another client" in r.output
    assert run("info", "--port", "emu://one").exit_code == 0  # free again once it has left
