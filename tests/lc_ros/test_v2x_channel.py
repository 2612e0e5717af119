"""lc_ros.v2x_channel: the loss share, the burst length and the delay it is set to, seeded."""

import numpy as np
import pytest
from lc_ros.config_io import ConfigError
from lc_ros.v2x_channel import DOWNLINK, UPLINK, ChannelSettings, V2xChannel

DRAWS = 200_000


def _fates(settings: ChannelSettings, seed=3, direction=DOWNLINK):
    channel = V2xChannel(settings, seed, direction)
    arrivals = [channel.arrival(0.1 * k) for k in range(DRAWS)]
    lost = np.array([a is None for a in arrivals])
    delays = np.array([a - 0.1 * k for k, a in enumerate(arrivals) if a is not None])
    return lost, delays


def _runs(lost: np.ndarray) -> np.ndarray:
    """Lengths of the runs of consecutive losses."""
    edges = np.diff(np.concatenate([[0], lost.astype(int), [0]]))
    return np.flatnonzero(edges == -1) - np.flatnonzero(edges == 1)


@pytest.mark.parametrize(("loss", "burst"), [(0.1, 0.0), (0.3, 0.0), (0.1, 4.0), (0.3, 2.0), (0.3, 8.0)])
def test_the_loss_share_and_the_mean_burst_are_what_they_are_set_to(loss, burst):
    lost, _ = _fates(ChannelSettings(loss=loss, burst=burst))
    runs = _runs(lost)
    expected_run = burst if burst else 1.0 / (1.0 - loss)  # independent losses: geometric runs
    assert lost.mean() == pytest.approx(loss, abs=0.01)
    assert runs.mean() == pytest.approx(expected_run, rel=0.05)


def test_the_delay_is_the_latency_plus_an_exponential_jitter():
    _, delays = _fates(ChannelSettings(latency=0.05, jitter=0.02, loss=0.1))
    assert delays.min() >= 0.05 - 1e-12
    assert delays.mean() == pytest.approx(0.07, rel=0.02)
    assert np.median(delays - 0.05) == pytest.approx(0.02 * np.log(2), rel=0.03)
    _, fixed = _fates(ChannelSettings(latency=0.1))
    assert len(fixed) == DRAWS and np.allclose(fixed, 0.1)


def test_same_seed_same_fates_other_seed_or_direction_others():
    settings = ChannelSettings(latency=0.05, jitter=0.01, loss=0.3, burst=3.0)
    first, again = _fates(settings), _fates(settings)
    assert np.array_equal(first[0], again[0]) and np.array_equal(first[1], again[1])
    assert not np.array_equal(first[0], _fates(settings, seed=4)[0])
    assert not np.array_equal(first[0], _fates(settings, direction=UPLINK)[0])


def test_settings_parse_and_bad_values_are_named():
    assert ChannelSettings.parse("latency=0.05, loss=0.1") == ChannelSettings(latency=0.05, loss=0.1)
    assert ChannelSettings.parse("").ideal
    for text, named in (("loss=1.0", "channel.loss: 1 is outside"), ("latency=-1", "channel.latency"),
                        ("delay=0.1", "'delay=0.1' is not name=value"), ("loss=x", "channel.loss: 'x'"),
                        ("loss=0.3,burst=0.5", "channel.burst: 0.5 is outside [1, 1000]")):  # fmt: skip
        with pytest.raises(ConfigError, match=named.replace("[", r"\[").replace("(", r"\(")):
            ChannelSettings.parse(text)
