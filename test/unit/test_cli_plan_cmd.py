"""``tmkit plan``'s Ctrl-C handling: a first SIGINT only sets a flag (so no
KeyboardInterrupt can land inside a lock the planning thread needs), a second raises
KeyboardInterrupt, and the previous handler comes back afterwards."""

from __future__ import annotations

import os
import signal
import threading

import pytest

from tmkit.cli.plan_cmd import interrupt_flag


def test_a_first_interrupt_only_sets_the_flag_and_a_second_raises() -> None:
    before = signal.getsignal(signal.SIGINT)
    with pytest.raises(KeyboardInterrupt), interrupt_flag() as interrupts:
        assert interrupts == []
        os.kill(os.getpid(), signal.SIGINT)
        threading.Event().wait(0.05)  # the handler runs in this (the main) thread
        assert interrupts == [signal.SIGINT]
        os.kill(os.getpid(), signal.SIGINT)
        threading.Event().wait(0.5)
        pytest.fail("the second interrupt did not raise")
    assert signal.getsignal(signal.SIGINT) is before


def test_off_the_main_thread_it_installs_nothing() -> None:
    seen: list[object] = []

    def run() -> None:
        with interrupt_flag() as interrupts:
            seen.append(interrupts)
            seen.append(signal.getsignal(signal.SIGINT))

    before = signal.getsignal(signal.SIGINT)
    thread = threading.Thread(target=run)
    thread.start()
    thread.join()
    assert seen == [[], before]
