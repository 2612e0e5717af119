"""A late and lossy V2X link in simulation time, seeded: when (or whether) each message arrives.

Each direction of the RSU-vehicle link (the request up, the plan down) is a `V2xChannel`: a
message sent at t arrives at t + latency + jitter, jitter exponential with mean `jitter` (the
long right tail measured on C-V2X and ITS-G5 links: Bazzi et al. 2017, Hegde et al. 2022), or
is lost. Losses come in bursts by the two-state Gilbert model (Gilbert 1960): in the bad state
every message is lost, in the good state none; `loss` is the share of messages lost in the long
run and `burst` the mean number of consecutive losses (0: independent losses, Bernoulli(loss)).
Every draw is one generator's, in the order the messages are sent, so a run with the same seed
and sends is the same run.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lc_ros.config_io import ConfigError

UPLINK, DOWNLINK = 0, 1  # the vehicle's requests; the RSU's plans and answers


@dataclass(frozen=True)
class ChannelSettings:
    """The link's parameters (each direction the same; its own draws)."""

    latency: float = 0.0  # s, every message's fixed one-way delay
    jitter: float = 0.0  # s, mean of the exponential delay added to it
    loss: float = 0.0  # share of messages lost in the long run, 0 <= loss < 1
    burst: float = 0.0  # mean length of a run of lost messages (messages); 0 = independent losses

    def __post_init__(self):
        for name, value, low, high in (("latency", self.latency, 0.0, 10.0), ("jitter", self.jitter, 0.0, 10.0),
                                       ("loss", self.loss, 0.0, 0.99)):  # fmt: skip
            if not low <= value <= high:
                raise ConfigError(f"channel.{name}: {value:g} is outside [{low:g}, {high:g}]")
        shortest = max(1.0, self.loss / (1.0 - self.loss))  # a run is a message at least; entering bad p <= 1
        if self.burst and not shortest <= self.burst <= 1000.0:
            raise ConfigError(
                f"channel.burst: {self.burst:g} is outside [{shortest:.3g}, 1000] for loss {self.loss:g}; "
                "0 = independent losses"
            )

    @property
    def ideal(self) -> bool:
        return self.latency == 0.0 and self.jitter == 0.0 and self.loss == 0.0

    @classmethod
    def parse(cls, text: str) -> ChannelSettings:
        """From `latency=0.05,jitter=0.01,loss=0.1,burst=3` (any subset; '' = the ideal link)."""
        values = {}
        for item in filter(None, (part.strip() for part in text.split(","))):
            name, _, value = item.partition("=")
            if name not in cls.__dataclass_fields__ or not value:
                raise ConfigError(f"channel: {item!r} is not name=value with name one of latency, jitter, loss, burst")
            try:
                values[name] = float(value)
            except ValueError:
                raise ConfigError(f"channel.{name}: {value!r} is not a number") from None
        return cls(**values)

    def label(self) -> str:
        burst = f", bursts of {self.burst:g}" if self.burst else ""
        jitter = f" + exp({self.jitter * 1e3:g} ms)" if self.jitter else ""
        return f"{self.latency * 1e3:g} ms{jitter}, {self.loss:.0%} lost{burst}"


class V2xChannel:
    """One direction of the link: `arrival(t)` of each message sent, in send order."""

    def __init__(self, settings: ChannelSettings, seed: int, direction: int):
        self.settings = settings
        self.rng = np.random.default_rng([seed, direction])
        self.bad = False  # the Gilbert model's state, drawn per message
        self.sent = self.lost = 0
        loss, burst = settings.loss, settings.burst
        # per-message transitions: bad -> good 1/burst; good -> bad so that the bad share is `loss`
        self.leave_bad = 1.0 / burst if burst else 1.0 - loss
        self.enter_bad = loss * self.leave_bad / (1.0 - loss) if loss else 0.0

    def arrival(self, t: float) -> float | None:
        """When the message sent at `t` arrives (s), or None: lost."""
        self.sent += 1
        if self.settings.burst:
            self.bad = self.rng.random() < (1.0 - self.leave_bad if self.bad else self.enter_bad)
        else:
            self.bad = self.rng.random() < self.settings.loss
        jitter = self.rng.exponential(self.settings.jitter) if self.settings.jitter else 0.0
        if self.bad:
            self.lost += 1
            return None
        return t + self.settings.latency + jitter
