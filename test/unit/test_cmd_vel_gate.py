"""CmdVelGate: the steps at which the lock-step waits for move_base's cmd_vel."""
import pytest

from followme.sim.cmd_vel_gate import FULL, SHORT, CmdVelGate

DT, PERIOD = 0.02, 0.1


def steps(start, end):
    return [round(start + i * DT, 6) for i in range(int(round((end - start) / DT)) + 1)]


def test_nothing_is_due_before_the_first_command():
    gate = CmdVelGate(PERIOD, DT)
    assert all(gate.wait_at(t) is None for t in steps(0.0, 1.0))


def test_a_command_makes_the_next_due_one_period_later():
    gate = CmdVelGate(PERIOD, DT)
    gate.command(0.46)
    waits = []
    for t in steps(0.46, 0.8):
        if gate.wait_at(t):
            waits.append(t)
            gate.done(t)                   # missed: the next cycle is a period later
    assert waits == pytest.approx([0.56, 0.66, 0.76])
    gate2 = CmdVelGate(PERIOD, DT)
    gate2.command(0.46)
    assert gate2.wait_at(0.54) is None and gate2.wait_at(0.56) == FULL
    gate2.command(0.56)                                     # answered in the wait
    assert gate2.answered(0.56) and gate2.wait_at(0.56) is None
    gate2.done(0.56)
    assert gate2.counts["answered"] == 1 and gate2.wait_at(0.64) is None
    assert gate2.wait_at(0.66) == FULL


def test_a_missed_cycle_moves_the_due_time_and_gives_up_after_max_misses():
    gate = CmdVelGate(PERIOD, DT, max_misses=2)
    gate.command(0.0)
    for t in (0.1, 0.2):
        assert gate.wait_at(t) == FULL
        gate.done(t)
    assert gate.wait_at(0.3) == FULL
    gate.done(0.3)                  # third miss in a row: move_base's loop has stopped
    assert gate.due is None and gate.counts["missed"] == 3
    assert all(gate.wait_at(t) is None for t in steps(0.3, 1.0))


def test_a_new_goal_gives_its_cycle_a_short_wait():
    gate = CmdVelGate(PERIOD, DT)
    gate.command(1.0)
    gate.goal()
    assert gate.wait_at(1.1) == SHORT
    gate.done(1.1)                  # planning: no command in that cycle
    assert gate.wait_at(1.2) == FULL


def test_a_goal_from_idle_waits_for_moves_base_start_command():
    gate = CmdVelGate(PERIOD, DT)
    gate.goal()                     # nothing was due: move_base's first zero twist sets the phase
    assert gate.wait_at(2.1) is None
    gate.command(2.0)
    assert gate.wait_at(2.1) == FULL


def test_idle_stops_waiting():
    gate = CmdVelGate(PERIOD, DT)
    gate.command(0.0)
    gate.idle()
    assert gate.wait_at(0.1) is None


@pytest.mark.parametrize("period, dt", [(0.1, 0.03), (0.0, 0.02), (0.1, float("nan"))])
def test_bad_periods_are_refused(period, dt):
    with pytest.raises(ValueError):
        CmdVelGate(period, dt)
