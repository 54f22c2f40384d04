"""`usmctl foxglove` against a real usmd: the advertised channels and schemas,
delivery of the state stream to one, two and beside a stalled client, events,
stats and doctor, commands refused or accepted, bad subprotocols and arguments."""

from __future__ import annotations

import json
import re
import select
import signal
import subprocess
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest
from websockets.exceptions import InvalidStatus

import usm
from conftest import START_LIMIT_S, stop_process, unique_instance, usmctl_path
from foxglove_client import (ERROR, INFO, FoxgloveClient, StalledClient, connect,
                             encode_service_call_request, parse_message_data)

URL = re.compile(r"ws://(\S+?)[;\s]")
FIRST_LINE = re.compile(
    r"usmctl foxglove: serving instance '(?P<instance>[^']+)' on ws://127\.0\.0\.1:\d+; "
    r"commands (?P<commands>off|accepted)\n")
TOPICS = ("/usm/state", "/usm/events", "/usm/stats", "/usm/doctor")
TICK_HZ = 976  # the loop's period is 1.024 ms
SPAN_NS = 3_000_000_000  # of the daemon's own time
COLLECT_LIMIT_S = 30.0
COMMAND_LIMIT_S = 10.0
STALL_S = 8.0
SETPOINT = {"command": "setpoint", "position": "36deg"}


class Bridge:
    """A running `usmctl foxglove` and the ws:// URL its first line names."""

    def __init__(self, instance: str, options: tuple[str, ...], log: Path) -> None:
        self.instance = instance
        self.log = log
        with open(log, "wb") as stderr:
            self.process = subprocess.Popen(
                [usmctl_path(), "--instance", instance, "foxglove", "--bind", "127.0.0.1:0",
                 *options],
                stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=stderr, text=True)
        ready, _, _ = select.select([self.process.stdout], [], [], START_LIMIT_S)
        self.first_line = self.process.stdout.readline() if ready else ""
        found = URL.search(self.first_line)
        if found is None:
            self.stop()
            raise RuntimeError(f"usmctl foxglove printed {self.first_line!r}, "
                               f"stderr {log.read_text()!r}")
        self.url = f"ws://{found.group(1)}"
        # Whatever else it prints must not fill the pipe.
        threading.Thread(target=self.process.stdout.read, daemon=True).start()

    def stop(self) -> int:
        """Ctrl-C, then the exit code (killed after STOP_LIMIT_S)."""
        return stop_process(self.process, signal.SIGINT)


@pytest.fixture
def start_bridge(daemon, tmp_path):
    """Starts `usmctl foxglove` on the test's daemon (`start_bridge("--allow-commands")`);
    each must leave on Ctrl-C with exit code 0."""
    started: list[Bridge] = []

    def start(*options: str) -> Bridge:
        bridge = Bridge(daemon, options, tmp_path / f"foxglove-{len(started)}.log")
        started.append(bridge)
        return bridge

    yield start
    for bridge in started:
        assert bridge.stop() == 0, f"usmctl foxglove exited {bridge.process.returncode}: " \
                                   f"{bridge.log.read_text()}"


@pytest.fixture
def bridge(start_bridge) -> Bridge:
    return start_bridge()


def collect_states(client: FoxgloveClient, subscription_id: int,
                   span_ns: int = SPAN_NS) -> list[dict]:
    """The decoded /usm/state samples until they span `span_ns` of their timestamps."""
    samples: list[dict] = []
    for message in client.messages(COLLECT_LIMIT_S):
        if message.subscription_id == subscription_id:
            samples.append(json.loads(message.payload))
            if samples[-1]["timestamp_ns"] - samples[0]["timestamp_ns"] >= span_ns:
                return samples
    pytest.fail(f"{len(samples)} samples in {COLLECT_LIMIT_S} s did not span {span_ns / 1e9} s")


def assert_most_ticks(samples: list[dict], span_s: float = SPAN_NS / 1e9) -> None:
    """Strictly increasing seq, and at least 90 % of the states the daemon
    published between the first and the last (its seq counts them; a tick
    the daemon itself skipped on this busy VM, counted as an overrun, was
    never a message)."""
    seqs = [sample["seq"] for sample in samples]
    assert all(b > a for a, b in zip(seqs, seqs[1:])), "seq is not strictly increasing"
    spanned = seqs[-1] - seqs[0]
    ticks = samples[-1]["tick"] - samples[0]["tick"]
    assert ticks >= span_s * TICK_HZ * 0.99, f"{ticks} ticks over {span_s} s"
    assert len(seqs) / (spanned + 1) >= 0.9, f"{len(seqs)} of {spanned + 1} states received"


def assert_fits_schema(sample: dict, schema: dict) -> None:
    """Every field the schema requires is there. The state's schema is the
    recordings', which requires none (a field an older recording lacks reads
    as its default): a live state carries every property it names."""
    wanted = schema.get("required") or list(schema["properties"])
    missing = [name for name in wanted if name not in sample]
    assert missing == [], f"fields missing: {missing}"
    unknown = [name for name in sample if name not in schema["properties"]]
    assert unknown == [], f"fields the schema does not name: {unknown}"
    for name in ("seq", "position_counts"):
        assert type(sample[name]) is int, (name, sample[name])


def subscribed(bridge: Bridge, topic: str = "/usm/state") -> tuple[FoxgloveClient, int]:
    client = connect(bridge.url)
    return client, client.subscribe(topic)


def counts_at(axis: usm.Axis, degrees: float) -> int:
    return round(degrees / 360 * axis.state().counts_per_rev)


def wait_state(axis: usm.Axis, field: str, value: object,
               limit_s: float = COMMAND_LIMIT_S) -> None:
    deadline = time.monotonic() + limit_s
    while (found := getattr(axis.state(), field)) != value:
        assert time.monotonic() < deadline, f"{field} {found}, not {value}, after {limit_s} s"
        time.sleep(0.01)


def test_framing_matches_the_specification():
    # The bytes of foxglove's own snapshot of a service call request.
    assert encode_service_call_request(10, 12, "json", b'{"key": "value"}') == (
        b"\x02\x0a\x00\x00\x00\x0c\x00\x00\x00\x04\x00\x00\x00json" b'{"key": "value"}')
    frame = b"\x01" + (7).to_bytes(4, "little") + (123456789).to_bytes(8, "little") + b"{}"
    assert parse_message_data(frame) == (7, 123456789, b"{}")


def test_channels_and_schemas_are_advertised(bridge):
    line = FIRST_LINE.fullmatch(bridge.first_line)
    assert line and (line["instance"], line["commands"]) == (bridge.instance, "off"), \
        bridge.first_line
    with connect(bridge.url) as client:
        client.wait_until(lambda: all(t in client.channels for t in TOPICS), 10, "channels")
        for topic in TOPICS:
            channel = client.channels[topic]
            assert (channel.encoding, channel.schema_encoding) == ("json", "jsonschema"), topic
            assert isinstance(channel.schema, dict) and channel.schema, topic
        state = client.channels["/usm/state"]
        assert state.schema_name == "usm.v6.StateSample"
        assert {"seq", "position_counts", "setpoint_counts", "phase_deg"} <= set(
            state.schema["properties"])


def test_state_delivers_most_ticks(bridge):
    client, subscription_id = subscribed(bridge)
    with client:
        samples = collect_states(client, subscription_id)
        schema = client.channels["/usm/state"].schema
    for sample in samples:
        assert_fits_schema(sample, schema)
    assert_most_ticks(samples)


def test_two_clients_both_get_most_ticks(bridge):
    clients = [subscribed(bridge) for _ in range(2)]
    try:
        with ThreadPoolExecutor(2) as pool:
            results = list(pool.map(lambda c: collect_states(*c), clients))
    finally:
        for client, _ in clients:
            client.close()
    for samples in results:
        assert_most_ticks(samples)


def test_a_stalled_client_does_not_stall_another(bridge):
    client, subscription_id = subscribed(bridge)
    stalled = StalledClient(bridge.url, client.channels["/usm/state"].id)
    try:
        # Long enough to fill what holds its messages (some 6.5 s of them here:
        # a 4 MB socket buffer, the default Linux maximum, and the server's queue).
        time.sleep(STALL_S)
        with client:
            assert_most_ticks(collect_states(client, subscription_id))
        payloads, closed = stalled.drain(2.0)
        assert not closed, "the server closed the stalled client's connection"
        seqs = [json.loads(payload)["seq"] for payload in payloads]
        assert any(b - a > 1 for a, b in zip(seqs, seqs[1:])), \
            f"the stalled client missed nothing: {len(seqs)} states, not stalled long enough"
    finally:
        stalled.close()


def test_events_stats_and_doctor(bridge):
    with connect(bridge.url) as client:
        events, stats, doctor = (client.subscribe(t) for t in TOPICS[1:])
        subscribed_at = time.monotonic()
        # A state sample shows the server has taken the subscriptions (sent before it).
        state = client.subscribe("/usm/state")
        while client.receive(COLLECT_LIMIT_S).subscription_id != state:
            pass
        client.unsubscribe(state)
        with usm.Axis(bridge.instance) as axis:
            axis.disable()
            # Both at once may fall in one tick, which then changes no mode.
            wait_state(axis, "mode", "disabled")
            axis.enable()
        changes: list[tuple[str, str]] = []
        first_s: dict[int, float] = {}
        payloads: dict[int, dict] = {}
        for message in client.messages(COMMAND_LIMIT_S):
            if message.subscription_id == state:
                continue
            decoded = json.loads(message.payload)
            payloads.setdefault(message.subscription_id, decoded)
            first_s.setdefault(message.subscription_id, time.monotonic() - subscribed_at)
            if message.subscription_id == events:
                changes.append((decoded["from"], decoded["to"]))
            if ("disabled", "enabled") in changes and {stats, doctor} <= set(payloads):
                break
    assert ("enabled", "disabled") in changes and ("disabled", "enabled") in changes, changes
    assert stats in first_s and first_s[stats] <= 3.0, first_s
    assert {"ticks", "wakeup_latency_us"} <= set(payloads[stats])
    assert doctor in first_s and first_s[doctor] <= 6.0, first_s
    assert isinstance(payloads[doctor]["checks"], list)


def test_commands_are_refused_without_allow_commands(bridge):
    with usm.Axis(bridge.instance) as axis, connect(bridge.url) as client:
        before = axis.state().setpoint_counts
        channel_id = client.client_advertise("/usm/command", schema_name="usm.Command")
        since = len(client.statuses)
        client.publish(channel_id, json.dumps(SETPOINT).encode())
        refused = client.wait_status(ERROR, since, COMMAND_LIMIT_S)
        assert "--allow-commands" in refused.message
        ok, message = client.call_service("/usm/setpoint", {"position": "36deg"})
        assert not ok and "--allow-commands" in message, (ok, message)
        time.sleep(0.5)
        assert axis.state().setpoint_counts == before


def test_commands_are_accepted_with_allow_commands(start_bridge):
    bridge = start_bridge("--allow-commands")
    assert FIRST_LINE.fullmatch(bridge.first_line)["commands"] == "accepted"
    with usm.Axis(bridge.instance) as axis, connect(bridge.url) as client:
        channel_id = client.client_advertise("/usm/command", schema_name="usm.Command")
        since = len(client.statuses)
        client.publish(channel_id, json.dumps(SETPOINT).encode())
        wait_state(axis, "setpoint_counts", counts_at(axis, 36))
        client.wait_status(INFO, since, COMMAND_LIMIT_S)
        ok, response = client.call_service("/usm/move",
                                           {"position": "0deg", "velocity": "100deg/s"})
        assert ok, response
        moved = json.loads(response)
        assert {"command_id", "target_counts"} <= set(moved) and moved["target_counts"] == 0
        wait_state(axis, "setpoint_counts", 0)


@pytest.mark.parametrize("command, words", [
    ({"command": "setpoint", "position": "36"}, "deg"),
    ({"command": "fly"}, "setpoint"),
])
def test_a_bad_command_is_refused_with_what_is_accepted(start_bridge, command, words):
    bridge = start_bridge("--allow-commands")
    with usm.Axis(bridge.instance) as axis, connect(bridge.url) as client:
        before = axis.state()
        channel_id = client.client_advertise("/usm/command", schema_name="usm.Command")
        since = len(client.statuses)
        client.publish(channel_id, json.dumps(command).encode())
        refused = client.wait_status(ERROR, since, COMMAND_LIMIT_S)
        assert words in refused.message, refused
        time.sleep(0.5)
        after = axis.state()
    assert (after.setpoint_counts, after.last_command_id) == (
        before.setpoint_counts, before.last_command_id)


@pytest.mark.parametrize("offered", [["foxglove.websocket.v2"], []])
def test_another_subprotocol_is_refused(bridge, offered):
    with pytest.raises(InvalidStatus) as refused:
        connect(bridge.url, subprotocols=offered)
    assert refused.value.response.status_code == 400
    with connect(bridge.url) as client:  # still serving
        assert client.subprotocol == "foxglove.sdk.v1"


def run_bridge(instance: str, *options: str) -> subprocess.CompletedProcess:
    return subprocess.run([usmctl_path(), "--instance", instance, "foxglove", *options],
                          stdin=subprocess.DEVNULL, capture_output=True, text=True,
                          timeout=30)


def assert_one_line_error(done: subprocess.CompletedProcess) -> None:
    assert done.returncode != 0, done
    assert done.stdout == "", done
    lines = done.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("usmctl:"), done.stderr


def test_no_daemon_is_a_one_line_error():
    assert_one_line_error(run_bridge(unique_instance("nosuch"), "--bind", "127.0.0.1:0"))


@pytest.mark.parametrize("options", [
    ("--bind", "nonsense"),
    ("--bind", "127.0.0.1:0", "--rate", "0"),
    ("--bind", "127.0.0.1:0", "--rate", "abc"),
])
def test_bad_arguments_are_one_line_errors(daemon, options):
    assert_one_line_error(run_bridge(daemon, *options))


def test_rate_decimates_the_state(start_bridge):
    bridge = start_bridge("--rate", "100")
    client, subscription_id = subscribed(bridge)
    with client:
        samples = collect_states(client, subscription_id, span_ns=2_000_000_000)
    span_s = (samples[-1]["timestamp_ns"] - samples[0]["timestamp_ns"]) / 1e9
    assert 80 <= (len(samples) - 1) / span_s <= 110, f"{len(samples)} samples over {span_s} s"
    seqs = [sample["seq"] for sample in samples]
    assert all(b - a > 1 for a, b in zip(seqs, seqs[1:])), seqs
