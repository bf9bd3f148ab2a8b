"""The signal log and the run's record, without simulating: blocks handed to the sink,
Parquet parts written whole and read back, unreadable folders refused, stop requests."""

import json
import signal

import numpy as np
import pytest

from cocarry.errors import UnknownNameError
from cocarry.run.interrupt import stop_on_signals
from cocarry.run.record import RecordError, RunRecord, read_log, read_record
from cocarry.run.signals import Signals


def _fill(signals: Signals, ticks: int) -> None:
    for i in range(ticks):
        signals.add(t=0.005 * i, com=np.array([i, 2.0 * i, 3.0]), state=float(i % 3))


def test_blocks_reach_the_sink_whole_and_the_rest_on_close() -> None:
    blocks = []
    signals = Signals(block_rows=4, sink=lambda names, block: blocks.append(block.copy()))
    _fill(signals, 10)
    assert [len(b) for b in blocks] == [4, 4]
    signals.close()
    assert [len(b) for b in blocks] == [4, 4, 2]
    assert signals.names == ["t", "com_0", "com_1", "com_2", "state"]
    assert len(signals) == 10
    np.testing.assert_allclose(signals.array("com")[:, 1], 2.0 * np.arange(10))
    np.testing.assert_allclose(np.concatenate(blocks), signals.table())


def test_a_signal_the_first_tick_did_not_have_is_refused() -> None:
    signals = Signals()
    signals.add(t=0.0)
    with pytest.raises(UnknownNameError, match="unknown signal 'x'"):
        signals.add(t=0.1, x=1.0)


def test_parts_round_trip_and_an_unfinished_part_is_skipped(tmp_path) -> None:
    record = RunRecord(tmp_path)
    record.begin({"format": 1})
    signals = Signals(block_rows=3)
    signals.sink = lambda names, block: record.write_block(signals.layout, names, block, [])
    _fill(signals, 8)
    signals.close()
    assert sorted(p.name for p in record.log_dir.iterdir()) == [
        f"part-0000{i}.parquet" for i in range(3)
    ]
    (record.log_dir / "part-00003.parquet.tmp").write_bytes(b"half a part")
    back = read_log(record.log_dir)
    assert back.layout == signals.layout and back.names == signals.names
    np.testing.assert_array_equal(back.table(), signals.table())  # float64, lossless
    np.testing.assert_array_equal(back.array("com"), signals.array("com"))


def test_a_corrupt_part_or_a_foreign_folder_is_refused_with_its_name(tmp_path) -> None:
    with pytest.raises(RecordError, match=r"no run\.json"):
        read_record(tmp_path)
    (tmp_path / "run.json").write_text(json.dumps({"format": 99}))
    with pytest.raises(RecordError, match="format 99"):
        read_record(tmp_path)
    log = tmp_path / "log"
    log.mkdir()
    with pytest.raises(RecordError, match="no log parts"):
        read_log(log)
    (log / "part-00000.parquet").write_bytes(b"PAR1 not really")
    with pytest.raises(RecordError, match=r"part-00000\.parquet: unreadable"):
        read_log(log)


def test_a_first_signal_is_a_stop_request_and_a_second_acts_at_once() -> None:
    # the handlers before the block are Python's own, whatever an earlier test (a Ray
    # cluster, a viewer) left installed: the block puts back what it found
    before = {n: signal.getsignal(n) for n in (signal.SIGINT, signal.SIGTERM)}
    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    try:
        with stop_on_signals() as stop:
            assert not stop()
            signal.raise_signal(signal.SIGTERM)  # to this thread, handled at once
            assert stop() and stop.exit_code == 128 + signal.SIGTERM
            with pytest.raises(KeyboardInterrupt):
                signal.raise_signal(signal.SIGINT)  # the default handler is back
        assert signal.getsignal(signal.SIGTERM) == signal.SIG_DFL
    finally:
        for number, handler in before.items():
            signal.signal(number, handler)


def test_the_stage_clock_gives_each_stage_its_own_time() -> None:
    import time

    from cocarry.run.stages import STAGES, StageClock

    clock = StageClock(ticks=1)  # grows past its first allocation
    for _ in range(3):
        clock.start()
        time.sleep(0.002)
        clock.lap("physics")
        clock.lap("logging")
        time.sleep(0.001)
        clock.lap("physics")  # a stage lapped twice in a tick adds up
    ms = clock.per_tick_ms()
    assert set(ms) == set(STAGES) and all(len(v) == 3 for v in ms.values())
    assert all(p >= 3.0 for p in ms["physics"])
    assert all(x < 0.5 for x in ms["logging"]) and ms["walking"] == [0.0, 0.0, 0.0]
