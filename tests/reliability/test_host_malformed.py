"""Malformed topology files never reach the port.

Every file below is pushed with the real CLI (`syncgraph push FILE --port socket://...`,
a subprocess) at a TCP server on 127.0.0.1 that counts connections and bytes. Each run
must exit non-zero with one line naming the file, the line or TOML path and the field,
and the server must have seen no connection and zero bytes. A valid file pushed the same
way at a fake coordinator shows that the observation works (connection made, bytes counted).
"""

from __future__ import annotations

import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "host"))

from net_rig import CountingServer, fake_device_server  # noqa: E402

from syncgraph.proto import generated as g  # noqa: E402

HEAD = "modules = 2\nbase = 1000\n"
EDGE = '[[edges]]\nsrc = "{s}"\ndst = "{d}"\nweight = {w}\n'

CASES: dict[str, tuple[bytes, list[str]]] = {
    # name: (file contents, parts the one-line message must contain besides the file name)
    "bad node name": ((HEAD + EDGE.format(s="X3", d="L0", w=1)).encode(), [":4:", "edges[0].src", "unknown node 'X3'"]),
    "node of no module": ((HEAD + EDGE.format(s="L0", d="R7", w=1)).encode(), [":5:", "edges[0].dst", "unknown node"]),
    "duplicate edge": ((HEAD + EDGE.format(s="L0", d="L1", w=1) + EDGE.format(s="L0", d="L1", w=2)).encode(),
                       [":7:", "edges[1]", "duplicate edge L0 -> L1"]),
    "nan weight": ((HEAD + EDGE.format(s="L0", d="L1", w="nan")).encode(), [":6:", "edges[0].weight", "non-finite"]),
    "inf weight": ((HEAD + EDGE.format(s="L0", d="L1", w="-inf")).encode(), [":6:", "edges[0].weight", "non-finite"]),
    "weight wrong type": ((HEAD + EDGE.format(s="L0", d="L1", w='"strong"')).encode(),
                          [":6:", "edges[0].weight", "must be a number"]),
    "modules wrong type": (b'modules = "nine"\nbase = 1000\n', [":1:", "modules", "must be an integer"]),
    "missing weight": ((HEAD + '[[edges]]\nsrc = "L0"\ndst = "L1"\n').encode(),
                       [":3:", "edges[0]", "missing field 'weight'"]),
    "missing modules": (b"base = 1000\n", ["modules", "missing field 'modules'"]),
    "too many modules": (f"modules = {g.MAX_MODULES + 1}\nbase = 1000\n".encode(),
                         [":1:", "modules", "capacity exceeded"]),
    "comparator out of range": (b"modules = 1\n[nodes]\nL0 = 1000\nR0 = 2001\n", [":4:", "nodes.R0", "outside 0..2000"]),
    "10 MB file": (HEAD.encode() + b"# padding\n" * (1 << 20), ["larger than 1048576 bytes"]),
    "non-UTF-8 bytes": (HEAD.encode() + b'# caf\xe9\n' + EDGE.format(s="L0", d="L1", w=1).encode(),
                        [":3:", "not UTF-8"]),
}


def _push(args: list[str]) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, COLUMNS="400")
    return subprocess.run([sys.executable, "-m", "syncgraph", *args], capture_output=True, text=True,
                          timeout=60, env=env)


def test_malformed_files_fail_with_file_line_path_and_field_and_write_nothing(tmp_path: Path) -> None:
    files = {}
    for i, (name, (data, _)) in enumerate(CASES.items()):
        f = tmp_path / f"case{i}.toml"
        f.write_bytes(data)
        files[name] = f
    assert files["10 MB file"].stat().st_size > 10_000_000
    with CountingServer() as port:
        jobs = [("push", name, ["push", str(f), "--port", port.url]) for name, f in files.items()]
        jobs += [("record", name, ["record", "--topology", str(files[name]), "--seconds", "1",
                                   "--out", str(tmp_path / "run"), "--port", port.url])
                 for name in ("duplicate edge", "non-UTF-8 bytes")]
        with ThreadPoolExecutor(3) as pool:
            results = [(cmd, name, pool.submit(_push, args)) for cmd, name, args in jobs]
            results = [(cmd, name, f.result()) for cmd, name, f in results]
        connections, received = port.connections, len(port.received)
    for cmd, name, r in results:
        line = r.stderr.strip()
        assert r.returncode != 0, (cmd, name, r.stdout, r.stderr)
        assert "Traceback" not in r.stderr and line.count("\n") == 0, (cmd, name, r.stderr)
        assert line.startswith(f"Error: {files[name]}"), (cmd, name, line)
        for part in CASES[name][1]:
            assert part in line, (cmd, name, part, line)
    assert connections == 0 and received == 0, f"{connections} connections, {received} bytes reached the port"
    assert not any(tmp_path.glob("run.*"))


def test_the_port_observation_sees_a_valid_push(tmp_path: Path) -> None:
    """Control: the same command with a valid file does connect and write (so zero above means zero)."""
    f = tmp_path / "ok.toml"
    f.write_text(HEAD + EDGE.format(s="L0", d="L1", w=1))
    with fake_device_server() as port:
        r = _push(["push", str(f), "--port", port.url])
        received = len(port.received)
    assert r.returncode == 0, r.stderr
    assert "table hash" in r.stdout and received > 0


@pytest.mark.parametrize("target", ["/dev/zero", "fifo"])
def test_special_files_are_refused_without_reading_them(tmp_path: Path, target: str) -> None:
    """A device node or a FIFO named as the topology: refused at once (reading would hang or fill memory)."""
    path = Path(target)
    if target == "fifo":
        path = tmp_path / "topo.fifo"
        os.mkfifo(path)
    with CountingServer() as port:
        r = _push(["push", str(path), "--port", port.url])
        assert port.connections == 0 and not port.received
    assert r.returncode != 0 and "not a regular file" in r.stderr and str(path) in r.stderr
