"""`usm.Axis(..., connect=...)`: an axis through its usm-gateway, as from
another host (docs/remote.md): the same calls, waits and words, and the
network's own errors."""

from __future__ import annotations

import numpy as np
import pytest

import usm
from conftest import free_port


def test_a_remote_axis_moves_waits_streams_and_is_refused_in_the_local_words(gateway):
    instance, endpoint = gateway
    axis = usm.Axis(instance, connect=endpoint)
    assert repr(axis) == f"usm.Axis({instance!r}, connect={endpoint!r})"
    arrived = axis.move(36, unit="deg", wait=True)
    assert arrived.target_counts == 1000
    assert abs(arrived.state.position_counts - 1000) <= 1
    held = axis.setpoint(-10, unit="deg", wait=True)
    assert held.target_counts == round(-10 / 360 * axis.state().counts_per_rev)

    states = axis.states("0.5s")
    assert len(states) > 400
    assert np.all(np.diff(states["seq"].astype(np.int64)) == 1)
    stream = axis.stream()
    seqs = [next(stream).seq for _ in range(50)]
    assert seqs == list(range(seqs[0], seqs[0] + 50))
    assert stream.missed == 0

    axis.disable()
    with pytest.raises(usm.Refused) as remote:
        axis.move(10, unit="deg")
    with pytest.raises(usm.Refused) as local:
        usm.Axis(instance).move(10, unit="deg")
    assert str(remote.value) == str(local.value)
    assert remote.value.reason == local.value.reason == "DriveDisabled"
    assert "the drive is disabled" in str(remote.value)
    axis.enable()
    assert any(e.to_mode == "enabled" for e in axis.events(0.2))
    with pytest.raises(usm.UsmError, match="does not work over a remote connection"):
        axis.set(kp=3)


def test_remote_mistakes_raise_the_matching_errors_in_words(gateway):
    instance, endpoint = gateway
    with pytest.raises(usm.HostUnreachable, match="host unreachable: no usm-gateway answered"):
        usm.Axis(instance, connect=f"tcp/127.0.0.1:{free_port()}")
    with pytest.raises(usm.NoDaemon, match="serves instance 'nosuch'"):
        usm.Axis("nosuch", connect=endpoint)
    with pytest.raises(usm.NoDaemon, match="on host 'elsewhere'"):
        usm.Axis(instance, connect=endpoint, host="elsewhere")
    with pytest.raises(ValueError, match="use tcp/HOST:PORT"):
        usm.Axis(instance, connect="127.0.0.1:7447")
    with pytest.raises(ValueError, match="cannot name a host"):
        usm.Axis(instance, connect=endpoint, host="a/b")
    with pytest.raises(ValueError, match="use it with connect="):
        usm.Axis(instance, host="bench2")
