"""SMACH-style state machinery: states with declared outcomes, and tables of transitions.

ROS-free and generic (no follower specifics): a :class:`State` declares its ``outcomes``; a
:class:`Container` (SMACH's StateMachine container) holds named states and a (state, outcome) ->
next table whose targets are its own states or its own outcomes, so a container is itself a state
and nests; :class:`StateMachine` is the top level, which never ends. A state may decline to be
entered (:meth:`State.skip`): the container then follows that outcome's row at once, in the
same step, so a sub-step with nothing to do costs no time.
"""
import logging
from typing import Any, List, Mapping, NamedTuple, Optional, Tuple

LOG = logging.getLogger("followme.core.follower.fsm")


class Outcome(NamedTuple):
    """A state's outcome ``label`` (one of its declared outcomes) and the human-readable cause."""

    label: str
    cause: str


#: what :meth:`State.execute` returns: the outcome (None = stay) and the actions to carry out
StepResult = Tuple[Optional[Outcome], List[Any]]


class State:
    """One state: declared ``outcomes``; :meth:`enter` on arrival, :meth:`execute` every step.

    ``execute`` returns ``(outcome, actions)``; an outcome of None means "stay in this state".
    """

    outcomes: Tuple[str, ...] = ()

    def skip(self, userdata, observation, now: float) -> Optional[Outcome]:
        """An outcome when there is nothing to do here
        (the state is then not entered), else None."""
        return None

    def enter(self, userdata, observation, now: float) -> List[Any]:
        """Called when the machine arrives in this state; returns actions."""
        return []

    def execute(self, userdata, observation, now: float) -> StepResult:
        raise NotImplementedError


def check_table(states: Mapping[str, State], transitions: Mapping[Tuple[str, str], str],
                initial: str, ends: Tuple[str, ...] = ()) -> None:
    """ValueError unless ``initial`` is a state and every declared outcome leads
    to a state or an end."""
    if initial not in states:
        raise ValueError(f"initial state {initial!r} is not in states {sorted(states)}")
    for name, state in states.items():
        for outcome in state.outcomes:
            target = transitions.get((name, outcome))
            if target not in states and target not in ends:
                raise ValueError(f"transitions: outcome {outcome!r} of state {name!r} leads to "
                                 f"{target!r}, not a state{' or an outcome' if ends else ''}")


class Container(State):
    """Named states run one at a time; a transition to one of ``outcomes`` ends the container.

    The container's own ``outcomes`` are the ends its table may lead to; :attr:`current` is the
    running state's name (None before :meth:`enter` and after the end).
    """

    def __init__(self, name: str, states: Mapping[str, State],
                 transitions: Mapping[Tuple[str, str], str], initial: str,
                 outcomes: Tuple[str, ...]) -> None:
        check_table(states, transitions, initial, outcomes)
        self.name = name
        self.states = dict(states)
        self.transitions = dict(transitions)
        self.initial = initial
        self.outcomes = tuple(outcomes)
        self.current: Optional[str] = None
        self._pending_end: Optional[Outcome] = None

    def _arrive(self, name: str, userdata, observation,
                now: float) -> Tuple[Optional[Outcome], List[Any]]:
        """Enter ``name``, following skips; returns (container outcome or None, actions)."""
        while True:
            state = self.states[name]
            declined = state.skip(userdata, observation, now)
            if declined is None:
                self.current = name
                return None, list(state.enter(userdata, observation, now))
            following = self._follow(name, declined)
            if following in self.outcomes:
                self.current = None
                return Outcome(following, declined.cause), []
            name = following

    def _follow(self, name: str, outcome: Outcome) -> str:
        if outcome.label not in self.states[name].outcomes:
            raise RuntimeError(f"state {self.name}/{name} returned undeclared outcome "
                               f"{outcome.label!r}")
        following = self.transitions[(name, outcome.label)]
        LOG.info("%s/%s -> %s on %s: %s", self.name, name, following, outcome.label, outcome.cause)
        return following

    def skip(self, userdata, observation, now: float) -> Optional[Outcome]:
        return None

    def enter(self, userdata, observation, now: float) -> List[Any]:
        ended, actions = self._arrive(self.initial, userdata, observation, now)
        self._pending_end = ended
        return actions

    def execute(self, userdata, observation, now: float) -> StepResult:
        if self._pending_end is not None:
            ended, self._pending_end = self._pending_end, None
            return ended, []
        outcome, actions = self.states[self.current].execute(userdata, observation, now)
        if outcome is None:
            return None, list(actions)
        following = self._follow(self.current, outcome)
        if following in self.outcomes:
            self.current = None
            return Outcome(following, outcome.cause), list(actions)
        ended, more = self._arrive(following, userdata, observation, now)
        return ended, list(actions) + more


class StateMachine:
    """The top level: named states, a (state, outcome) -> state table, one current state, forever.

    The constructor checks that every declared outcome has a transition to a known state.
    """

    def __init__(self, states: Mapping[str, State], transitions: Mapping[Tuple[str, str], str],
                 initial: str, userdata) -> None:
        check_table(states, transitions, initial)
        self.states = dict(states)
        self.transitions = dict(transitions)
        self.userdata = userdata
        self.current = initial

    def run(self, observation, now: float) -> List[Any]:
        """Run the current state once on ``observation`` at ``now``; returns the actions."""
        state = self.states[self.current]
        outcome, actions = state.execute(self.userdata, observation, now)
        if outcome is None:
            return list(actions)
        if outcome.label not in state.outcomes:
            raise RuntimeError(f"state {self.current!r} returned undeclared outcome "
                               f"{outcome.label!r}")
        following = self.transitions[(self.current, outcome.label)]
        LOG.info("%s -> %s on %s: %s", self.current, following, outcome.label, outcome.cause)
        self.current = following
        return list(actions) + self.states[following].enter(self.userdata, observation, now)
