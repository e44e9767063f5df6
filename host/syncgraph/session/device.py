"""The device session: ``with syncgraph.connect(url) as dev: dev.push(t); rec = dev.run_for(10)``.

One :class:`Device` wraps one link to a coordinator (or the emulator, or a
module being provisioned). Every method is one or a few protocol requests;
refusals raise :class:`~syncgraph.errors.DeviceError` naming the request, the
device's status and its reason.
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any, Callable, Sequence

import serial

from syncgraph.errors import DeviceError, DeviceLost, HandshakeError, LinkError, PortBusyError, TopologyError
from syncgraph.link import open_link
from syncgraph.link.transports import reconnectable
from syncgraph.proto import generated as g
from syncgraph.recording.model import Recording, from_telemetry, message_dict
from syncgraph.session.connection import Connection, FrameSink
from syncgraph.session.handshake import handshake
from syncgraph.session.waiting import run_lockstep, run_wall
from syncgraph.topology.calibration import Curve
from syncgraph.topology.loader import load_topology
from syncgraph.topology.model import Topology

Progress = Callable[[float, float], None]
"""Called with (done, total) in device seconds (or bytes, for a push)."""


class Device:
    """An open, handshaken session with a device.

    Attributes:
        info: the device's handshake answer (``generated.Info``).
        url: what was opened.
        lockstep: True when device time advances only through sim_step (emulator in lockstep).
        reopen: opens the link again after a loss (None: a loss ends the session).
        reconnect_s: how long :meth:`run_for` keeps trying to get a lost device back.
        stall_s: silence after which a realtime :meth:`run_for` probes the device (None: 20 ticks, >= 1 s).
        restore: run after each reconnect (see :mod:`syncgraph.session.reconnect`).
        gaps: every link gap of this session, oldest first.
    """

    def __init__(self, port: serial.SerialBase, *, url: str = "", timeout_s: float = 1.0, retries: int = 2,
                 clock: str | None = None, sink: FrameSink | None = None,
                 reopen: Callable[[], serial.SerialBase] | None = None, reconnect_s: float = 30.0) -> None:
        self.url = url
        self.conn = Connection(port, timeout_s=timeout_s, retries=retries, sink=sink)
        self.reopen = reopen
        self.reconnect_s = reconnect_s
        self.stall_s: float | None = None
        self.restore: Callable[[Device], str] | None = None
        self.gaps: list[dict[str, Any]] = []
        self._clock = clock
        self.modules = 0
        self.adopt(self._first_handshake())
        # The emulator reports how many modules it simulates (a real coordinator's count is its table's).
        self.emulator_modules: int | None = getattr(port, "emulator_modules", None) if self.is_emulator else None
        if not self.modules and self.emulator_modules:
            self.modules = self.emulator_modules

    def _first_handshake(self) -> Any:
        """Handshake; a peer that closes the link after an error log (an emulator serving another
        client refuses a second one that way) is reported with what it said."""
        try:
            return handshake(self.conn)
        except DeviceLost as e:
            said = [m.text for m in self.conn.events.logs if int(m.level) >= int(g.LogLevel.error)]
            if not said:
                raise
            if "another client" in said[-1]:
                raise PortBusyError(f"port busy: {self.url} is used by another program ({said[-1]})") from None
            raise DeviceLost(f"{e}; before closing the device said: {said[-1]}") from None

    def adopt(self, info: Any) -> None:
        """Take a (new) handshake answer: after connecting and after every reconnect."""
        self.info = info
        self.tick_period_us = int(info.tick_period_us) or g.TICK_DEFAULT_US
        self.modules = int(info.modules) or self.modules  # a device reset without its table keeps our count
        self.lockstep = self._detect_lockstep() if self._clock is None else self._clock == "lockstep"

    # ---------------------------------------------------------------- lifecycle
    def close(self) -> None:
        """Close the link (stops an emu:// emulator)."""
        try:
            self.conn.port.close()
        except (serial.SerialException, OSError):
            pass

    def __enter__(self) -> "Device":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @property
    def is_emulator(self) -> bool:
        """The device answered the handshake as the emulator."""
        return int(self.info.role) == int(g.Role.emulator)

    def _detect_lockstep(self) -> bool:
        """An emulator that ACKs a zero-tick sim_step is in lockstep; hardware never is."""
        if not self.is_emulator:
            return False
        try:
            self.conn.request(g.SimStep(ticks=0))
            return True
        except DeviceError:
            return False

    def set_sink(self, sink: FrameSink | None) -> None:
        """Log every frame from now on to ``sink`` (None stops logging).

        Events collected so far are dropped, so a recording built with
        ``run_for(..., keep_earlier=True)`` holds exactly the telemetry in the log.
        """
        self.conn.take_events()
        self.conn.sink = sink

    def request(self, msg: Any, expect: type | None = None, **kw: Any) -> Any:
        """Send any request message and return its reply (see :meth:`Connection.request`)."""
        return self.conn.request(msg, expect, **kw)

    # ---------------------------------------------------------------- graph table
    def push(self, topology: Topology | str | Path, progress: Progress | None = None) -> int:
        """Send a topology (or a topology file), commit it and verify the read-back.

        The file is validated before anything is sent. Returns the table hash.

        Raises:
            TopologyError: the topology is invalid (nothing was sent).
            DeviceError: the device refused a step (status and reason in the message);
                the transfer is aborted and the device keeps its previous table.
        """
        t = topology if isinstance(topology, Topology) else load_topology(topology)
        if self.info.max_nodes and t.nodes > int(self.info.max_nodes):
            raise TopologyError(f"capacity exceeded: {t.nodes} nodes, this device holds {self.info.max_nodes}",
                                source=t.source, path="modules")
        if self.info.max_edges and len(t.edges) > int(self.info.max_edges):
            raise TopologyError(f"capacity exceeded: {len(t.edges)} edges, this device holds "
                                f"{self.info.max_edges}", source=t.source, path="edges")
        blob = t.to_blob()
        h = t.table_hash()
        # A chunk fills what the device's body limit leaves after table_chunk's own fields.
        chunk = max(16, min(g.MAX_CHUNK, int(self.info.max_body or g.MAX_BODY) - g.TableChunk.MIN_BODY))
        self.conn.request(g.TableBegin(total_len=len(blob), hash=h))
        try:
            for off in range(0, len(blob), chunk):
                self.conn.request(g.TableChunk(offset=off, data=blob[off:off + chunk]))
                if progress:
                    progress(min(off + chunk, len(blob)), len(blob))
            self.conn.request(g.TableCommit(hash=h))
        except DeviceError:
            self._abort_quietly()
            raise
        self._verify(blob, h)
        self.modules = t.modules
        if t.tick_period_us:
            self.tick_period_us = t.tick_period_us
        return h

    def _abort_quietly(self) -> None:
        try:
            self.conn.request(g.TableAbort())
        except (DeviceError, DeviceLost):
            pass

    def read_table(self) -> tuple[int, bytes]:
        """Read back the active table: (hash, blob)."""
        # Ask for no more than fits in one table_data reply within the device's body limit.
        step = max(16, min(g.MAX_CHUNK, int(self.info.max_body or g.MAX_BODY) - g.TableData.MIN_BODY))
        first = self.conn.request(g.TableRead(offset=0, max_len=step), g.TableData)
        data = bytearray(first.data)
        while len(data) < first.total_len:
            part = self.conn.request(g.TableRead(offset=len(data), max_len=step), g.TableData)
            if part.hash != first.hash:
                raise DeviceError("table_read", "active table changed while reading it back")
            if not part.data:
                raise DeviceError("table_read", f"device returned no bytes at offset {len(data)} "
                                                f"of {first.total_len}")
            data += part.data
        return int(first.hash), bytes(data)

    def _verify(self, blob: bytes, h: int) -> None:
        """Wait until the committed table is active (it swaps at a tick boundary), then compare bytes."""
        deadline = time.monotonic() + max(2.0, 4 * self.tick_period_us / 1e6)
        while True:
            try:
                active: int | None = self.conn.request(g.TableRead(offset=0, max_len=16), g.TableData).hash
            except DeviceError as e:
                if e.status != "not_found":  # not_found: no table yet, the first one is still pending
                    raise
                active = None
            if active == h:
                break
            if time.monotonic() > deadline:
                now = "no active table" if active is None else f"active table hash 0x{active:08X}"
                raise DeviceError("table_commit", f"device acknowledged the commit but still has {now}, "
                                                  f"not the pushed 0x{h:08X}")
            if self.lockstep:
                self.sim_step(1)
            else:
                self.conn.pump(min(0.05, self.tick_period_us / 1e6))
        got_hash, got = self.read_table()
        if got_hash != h or got != blob:
            raise DeviceError("table_read", f"read-back differs from the pushed table (hash 0x{got_hash:08X} "
                                            f"vs 0x{h:08X}, {len(got)} vs {len(blob)} bytes)")

    # ---------------------------------------------------------------- configuration and run control
    def set_bases(self, bases: Sequence[int], first: int = 0) -> None:
        """Replace the base comparators of nodes first..first+len-1."""
        self.conn.request(g.SetBases(first=first, bases=tuple(int(b) for b in bases)))

    def set_tick(self, period_ms: float) -> None:
        """Set the control tick period."""
        us = int(round(period_ms * 1000))
        self.conn.request(g.SetTick(period_us=us))
        self.tick_period_us = us

    def _run(self, op: g.RunOp) -> None:
        self.conn.request(g.RunControl(op=op))

    def start(self) -> None:
        """Start ticking and driving the legs."""
        self._run(g.RunOp.start)

    def stop(self) -> None:
        """Stop ticking; legs to comparator 0."""
        self._run(g.RunOp.stop)

    def estop(self) -> None:
        """Emergency stop: every leg to 0, latched until :meth:`arm`."""
        self._run(g.RunOp.estop)

    def arm(self) -> None:
        """Clear a latched emergency stop and re-arm the modules.

        After a fail-safe (a module that stopped hearing the coordinator, e.g.
        under a jammer) or an emergency stop the legs stay at 0 until this is
        called, unless :meth:`set_rearm_policy` forgives short fail-safes.
        """
        self._run(g.RunOp.arm)

    def set_mode(self, mode: str) -> None:
        """Choose how the law gathers its inputs: ``"centralized"`` (the default after every boot) or ``"distributed"``.

        Distributed: every module computes its own legs from its in-neighbours'
        phase reports and the coordinator becomes a gateway (telemetry is
        relayed from the reports it hears; losing it does not stop the
        collective). Chosen while stopped, the mode is the one the next
        :meth:`start` enters; while running, the rows are pushed to every module
        and all switch at one instant. Stop, estop and arm return the modules
        to centralized mode until the next start.

        Raises:
            ValueError: ``mode`` is not one of the two names.
            DeviceError: the device refused (e.g. no table to push).
        """
        ops = {"centralized": g.RunOp.centralized, "distributed": g.RunOp.distributed}
        if mode not in ops:
            raise ValueError(f"mode must be 'centralized' or 'distributed', got {mode!r}")
        self._run(ops[mode])

    def set_rearm_policy(self, max_failsafe_s: float) -> None:
        """Let the running coordinator re-arm a module whose fail-safe lasted at most ``max_failsafe_s``.

        0 (the coordinator's default after every boot) means never: only :meth:`arm`
        restarts a stopped module. An emergency stop is never cleared by the policy.
        The coordinator keeps the policy in RAM only, so set it again after a reboot.

        Raises:
            ValueError: ``max_failsafe_s`` is negative, not finite, or above
                REARM_MAX_FAILSAFE_MS (the device would refuse it).
        """
        if not math.isfinite(max_failsafe_s) or max_failsafe_s < 0:
            raise ValueError(f"max_failsafe_s must be a finite number >= 0, got {max_failsafe_s!r}")
        ms = int(round(max_failsafe_s * 1000))
        if ms > g.REARM_MAX_FAILSAFE_MS:
            raise ValueError(f"max_failsafe_s {max_failsafe_s} s is above the device's limit of "
                             f"{g.REARM_MAX_FAILSAFE_MS / 1000:g} s (REARM_MAX_FAILSAFE_MS)")
        self.conn.request(g.RearmPolicy(max_failsafe_ms=ms))

    def deactivate(self, module: int) -> None:
        """The paper's unit deactivation: the module neither sends nor receives."""
        self.conn.request(g.ModuleControl(module=module, op=g.ModuleOp.deactivate))

    def reactivate(self, module: int) -> None:
        """Let a deactivated module rejoin the graph."""
        self.conn.request(g.ModuleControl(module=module, op=g.ModuleOp.reactivate))

    def provision(self, device_id: int, network_id: int, key: bytes) -> None:
        """Store id, network id and the 16-byte network key (serial only; never logged by us)."""
        self.conn.request(g.Provision(device_id=device_id, network_id=network_id, key=bytes(key)))

    def stats(self) -> dict[str, int]:
        """The device counters by name (unknown indices as ``stat_<i>``)."""
        counters = self.conn.request(g.GetStats(), g.Stats).counters
        out = {}
        for i, v in enumerate(counters):
            try:
                out[g.Stat(i).name] = int(v)
            except ValueError:
                out[f"stat_{i}"] = int(v)
        return out

    # ---------------------------------------------------------------- calibration
    def calib_set(self, node: int, curve: Curve) -> None:
        """Store a leg's curve on the device."""
        self.conn.request(g.CalibSet(node=node, c0=curve.c0, c1=curve.c1, c2=curve.c2,
                                     cmp_min=curve.cmp_min, cmp_max=curve.cmp_max))

    def calib_get(self, node: int) -> Curve | None:
        """The leg's stored curve, or None if it has none."""
        d = self.conn.request(g.CalibGet(node=node), g.CalibData)
        return Curve(d.c0, d.c1, d.c2, d.cmp_min, d.cmp_max) if d.valid else None

    # ---------------------------------------------------------------- learner
    def learner_config(self, target_rad: float, weight: float, period_ms: int = 1350, epsilon_rad: float = 0.5,
                       ucb_c: float = 0.5, lock_cycles: int = 2) -> None:
        """Configure the onboard edge learner (defaults are the paper's)."""
        self.conn.request(g.LearnerConfig(target_rad=target_rad, weight=weight, period_ms=period_ms,
                                          epsilon_rad=epsilon_rad, ucb_c=ucb_c, lock_cycles=lock_cycles))

    def learner_candidates(self, candidates: Sequence[tuple[int, int, int]], clear: bool = True) -> None:
        """Set candidate links (left node, right node, sign), in frames of at most MAX_CANDIDATES."""
        cands = list(candidates)
        step = g.MAX_CANDIDATES
        for i in range(0, max(1, len(cands)), step):
            part = cands[i:i + step]
            self.conn.request(g.LearnerCandidates(clear=1 if (clear and i == 0) else 0,
                                                  left=tuple(c[0] for c in part), right=tuple(c[1] for c in part),
                                                  sign=tuple(c[2] for c in part)))

    def learner_control(self, op: g.LearnerOp | str) -> None:
        """Start, stop or clear the learner (``"start"``, ``"stop"``, ``"clear_links"``)."""
        self.conn.request(g.LearnerControl(op=g.LearnerOp[op] if isinstance(op, str) else op))

    def learner_status(self) -> Any:
        """The learner's state (``generated.LearnerState``)."""
        return self.conn.request(g.LearnerStatus(), g.LearnerState)

    # ---------------------------------------------------------------- simulation only
    def sim_step(self, ticks: int) -> None:
        """Run ``ticks`` ticks in lockstep (emulator only); returns when the device ACKs."""
        wait = max(5.0, self.conn.timeout_s)
        self.conn.request(g.SimStep(ticks=ticks), timeout_s=wait, idle=True)

    def sim_fault(self, fault: g.Fault | str, target: int, value: int = 0) -> None:
        """Inject a fault (emulator only)."""
        self.conn.request(g.SimFault(fault=g.Fault[fault] if isinstance(fault, str) else fault,
                                     target=target, value=value))

    def sim_plant(self, param: g.PlantParam | str, value: float, node: int = 255) -> None:
        """Set a plant parameter of one node or all (255) (emulator only)."""
        self.conn.request(g.SimPlant(param=g.PlantParam[param] if isinstance(param, str) else param,
                                     node=node, value=value))

    def sim_radio(self, loss: float = 0.0, burst_len: float = 1.0, latency_us: int = 0, jitter_us: int = 0,
                  duplicate: float = 0.0, reorder: float = 0.0) -> None:
        """Set the radio channel model (emulator only)."""
        self.conn.request(g.SimRadio(loss=loss, burst_len=burst_len, latency_us=latency_us, jitter_us=jitter_us,
                                     duplicate=duplicate, reorder=reorder))

    # ---------------------------------------------------------------- waiting in device time
    def run_for(self, seconds: float, progress: Progress | None = None, step_s: float = 1.0,
                keep_earlier: bool = False) -> Recording:
        """Let ``seconds`` of device time pass and return the telemetry received meanwhile.

        Lockstep emulator: sim_step in batches of about ``step_s``; otherwise the
        wall clock. Events received before the call (e.g. the tick a push waited
        for) are discarded unless ``keep_earlier``; call :meth:`collected` first to
        choose where a recording begins.

        If the link is lost and :attr:`reopen` is set, the device is reconnected
        (see :mod:`syncgraph.session.reconnect`) and the wait goes on: the outage
        is a gap in ``Recording.gaps``, and nothing received before it is lost. On
        the wall clock the outage counts towards ``seconds``; in lockstep the
        interrupted batch is stepped again.

        Raises:
            DeviceLost: the device vanished (and did not come back within
                :attr:`reconnect_s`); the exception's ``recording`` holds what arrived.
        """
        if not keep_earlier:
            self.conn.take_events()
        ticks_total = max(0, int(round(seconds * 1e6 / self.tick_period_us)))

        try:
            if self.lockstep:
                run_lockstep(self, ticks_total, step_s, progress)
            else:
                run_wall(self, seconds, progress)
        except DeviceLost as e:
            e.recording = self.collected()  # type: ignore[attr-defined]
            raise
        return self.collected()

    def link_counters(self) -> dict[str, int]:
        """Host counts and the device's counters, read at the same point of the stream.

        ``host_telemetry_rx`` is the number of good telemetry frames this session had
        received when the stats reply arrived; the device wrote every telemetry frame it
        counts in ``telemetry_tx`` before that reply, so on a lossless link the two
        differences between two calls are equal.
        """
        stats = self.stats()
        return {"host_telemetry_rx": self.conn.telemetry_at_reply, "host_frames_rx": self.conn.frames_rx,
                "host_frame_errors": self.conn.frame_errors, "host_bytes_rx": self.conn.bytes_rx,
                "gaps": len(self.gaps), **{f"device_{k}": v for k, v in stats.items()}}

    def active_table_hash(self) -> int | None:
        """Hash of the device's active table, or None if it has none."""
        try:
            return int(self.conn.request(g.TableRead(offset=0, max_len=16), g.TableData).hash)
        except DeviceError as e:
            if e.status == "not_found":
                return None
            raise

    def collected(self) -> Recording:
        """Everything collected since the last run_for/collected call, as a Recording."""
        ev = self.conn.take_events()
        return from_telemetry(ev.telemetry, ev.telemetry_rx_s, ev.learner, ev.logs,
                              modules=self.modules or None, gaps=ev.gaps)

    def describe(self) -> dict[str, Any]:
        """The handshake answer as plain data (for --json and RUN.json)."""

        d = message_dict(self.info)
        # ``modules``: the collective's count as far as known (the active table's, else the emulator's
        # own); ``table_modules``: the table's alone, 0 when the device has none.
        d["table_modules"] = d["modules"]
        d["modules"] = self.modules
        if self.emulator_modules is not None:
            d["emulator_modules"] = self.emulator_modules
        d["fingerprint"] = f"0x{int(self.info.fingerprint):08X}"
        d["url"] = self.url
        d["lockstep"] = self.lockstep
        return d


def connect(url: str | None = None, *, timeout_s: float = 1.0, retries: int = 2, clock: str | None = None,
            sink: FrameSink | None = None, reconnect_s: float = 30.0) -> Device:
    """Open ``url`` (None: the single ESP32 serial device attached), handshake, return a Device.

    Links that can come back (serial port paths, automatic selection, ``socket://``)
    are reopened by :meth:`Device.run_for` after a loss, for up to ``reconnect_s``
    seconds (0: never); ``emu://`` and ``loop://`` are not.

    Raises:
        LinkError: the link cannot be opened.
        HandshakeError: the device speaks another protocol version or schema.
        DeviceTimeout: nothing answered the handshake.
    """
    port = open_link(url)
    reopen = (lambda: open_link(url)) if reconnect_s > 0 and reconnectable(url) else None
    try:
        return Device(port, url=url or port.port or "", timeout_s=timeout_s, retries=retries, clock=clock, sink=sink,
                      reopen=reopen, reconnect_s=reconnect_s)
    except (DeviceError, DeviceLost) as e:
        refused = getattr(port, "startup_error", lambda: None)()
        _close_quietly(port)
        if refused:  # a one-shot emulator that exited on its options: say so, not "device lost"
            raise LinkError(f"{url}: the emulator refused its options: {refused}") from None
        raise e
    except BaseException:
        _close_quietly(port)
        raise


def _close_quietly(port: serial.SerialBase) -> None:
    try:
        port.close()
    except (serial.SerialException, OSError):
        pass


__all__ = ["Device", "connect", "DeviceError", "DeviceLost", "HandshakeError", "LinkError"]
