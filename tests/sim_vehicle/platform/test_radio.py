"""The radio model: transmission time, serialisation, bit errors, loss, latency, overflow."""

from __future__ import annotations

import asyncio
import itertools
import random

import pytest

from bridge import clock
from protocol import Decoder, Targets, encode
from sim_vehicle.platform.runner import PlatformRunner, Port
from sim_vehicle.radio import Radio, RadioConfig

FRAME = encode(Targets(((32.0356, 118.8146),) * 8, 2.0, 0.0, 0.0), seq=0)


def test_a_57_byte_frame_takes_9_9_ms_at_57600_baud() -> None:
    assert len(FRAME) == 57
    radio = Radio()
    when, data = radio.send(FRAME, 10.0) or (0.0, b"")
    assert data == FRAME
    assert when - 10.0 >= 57 * 10 / 57600 - 1e-12  # no sooner (to the rounding of 10.0 + t)
    assert when - 10.0 == pytest.approx(0.0098958, abs=1e-6)


def test_frames_queued_behind_each_other_are_serialised() -> None:
    radio = Radio(RadioConfig(baud=9600, latency_s=0.02))
    t_frame = 57 * 10 / 9600
    times = [radio.send(FRAME, 1.0) for _ in range(3)]
    assert [d[0] for d in times if d] == pytest.approx(
        [1.0 + t_frame * k + 0.02 for k in (1, 2, 3)]
    )
    # A frame sent after the line is free again starts at once.
    later = radio.send(FRAME, 5.0)
    assert later is not None and later[0] == pytest.approx(5.0 + t_frame + 0.02)


def test_a_slow_line_overflows_its_buffer_instead_of_queueing_forever() -> None:
    radio = Radio(RadioConfig(baud=1200, buffer_s=0.5))
    delivered = [radio.send(FRAME, k * 0.05) for k in range(100)]  # 20 Hz into 120 bytes/s
    assert radio.stats.frames_overflowed > 50
    times = [d[0] for d in delivered if d]
    assert max(b - a for a, b in zip([0.0, *times], times, strict=False)) < 0.5 + 1.0
    assert all(b > a for a, b in itertools.pairwise(times))


def test_bit_errors_flip_bits_at_the_rate_asked_for() -> None:
    radio = Radio(RadioConfig(ber=1e-3), random.Random(1))
    frames = 20000
    flipped = 0
    for k in range(frames):
        got = radio.send(FRAME, k * 0.01)
        assert got is not None
        flipped += sum(bin(a ^ b).count("1") for a, b in zip(got[1], FRAME, strict=True))
    assert flipped == radio.stats.bits_flipped
    assert flipped / (frames * 57 * 8) == pytest.approx(1e-3, rel=0.05)


def test_validation_of_radio_parameters() -> None:
    for bad in ({"baud": 0}, {"ber": 0.6}, {"loss": 1.5}, {"latency_s": -1.0}):
        with pytest.raises(ValueError):
            RadioConfig(**bad)


def _receive(radio: RadioConfig, seconds: float, seed: int = 0) -> Decoder:
    got: list[bytes] = []

    async def main() -> None:
        runner = PlatformRunner([Port("heli", got.append, radio)])
        await runner.run(seconds)

    clock.run(main(), speedup=None)
    d = Decoder()
    for chunk in got:
        d.feed(chunk)
    d.finish()
    return d


def test_bit_errors_and_loss_appear_as_crc_errors_and_sequence_gaps() -> None:
    clean = _receive(RadioConfig(), 30.0)
    assert clean.stats.messages["TARGETS"] == 600
    assert clean.stats.crc_errors == clean.stats.seq_gaps == 0
    noisy = _receive(RadioConfig(ber=2e-4), 30.0)
    # P(frame hit) = 1 - (1 - 2e-4) ** 456, about 8.7 %: a few dozen of 600 frames.
    assert 20 < noisy.stats.crc_errors + noisy.stats.bad_headers < 100
    assert noisy.stats.seq_gaps > 0  # each corrupted frame is also a missing seq
    lossy = _receive(RadioConfig(loss=0.1), 30.0)
    assert lossy.stats.crc_errors == 0
    lost = 600 - lossy.stats.messages["TARGETS"]
    assert 30 < lost < 90
    assert lossy.stats.seq_gaps == lost


def test_runner_delivers_each_frame_at_its_radio_time() -> None:
    arrivals: list[float] = []

    async def main() -> None:
        loop = asyncio.get_running_loop()
        runner = PlatformRunner(
            [Port("heli", lambda data: arrivals.append(loop.time()), RadioConfig(latency_s=0.1))]
        )
        await runner.run(1.0)

    clock.run(main(), speedup=None)
    # The fixes go out every 50 ms from t = 0; each arrives 9.9 ms + 100 ms later.
    assert arrivals == pytest.approx(
        [0.05 * k + 57 * 10 / 57600 + 0.1 for k in range(len(arrivals))]
    )
    assert len(arrivals) == 18  # the ones sent by t = 1.0 and arrived by then


def test_jitter_spreads_arrivals_without_reordering_them() -> None:
    radio = Radio(RadioConfig(latency_s=0.1, jitter_s=0.04), random.Random(2))
    sent = [k * 0.05 for k in range(400)]
    times = [d[0] for d in (radio.send(FRAME, t) for t in sent) if d]
    delays = [a - t for a, t in zip(times, sent, strict=True)]
    frame_s = 57 * 10 / 57600
    assert min(delays) >= 0.1 + frame_s
    assert max(delays) <= 0.1 + frame_s + 0.04 + 1e-9
    assert max(delays) - min(delays) > 0.03  # spread, not a constant
    assert all(b > a for a, b in itertools.pairwise(times))


def test_bursts_hand_frames_over_together_in_order() -> None:
    radio = Radio(RadioConfig(burst_s=0.5))
    times = [d[0] for d in (radio.send(FRAME, k * 0.05) for k in range(40)) if d]
    assert all(b > a for a, b in itertools.pairwise(times))
    batches = itertools.groupby(times, key=lambda t: round(t * 2))  # per half second
    sizes = [len(list(group)) for _, group in batches]
    assert sizes == [10, 10, 10, 10]
    assert max(times) - min(times[-10:]) < 1e-4  # a batch arrives at one moment


@pytest.mark.parametrize("field", ["jitter_s", "burst_s", "latency_s"])
def test_negative_or_nan_delays_are_refused(field: str) -> None:
    for bad in (-0.01, float("nan")):
        with pytest.raises(ValueError, match="non-negative number of seconds"):
            RadioConfig(**{field: bad})
