"""The live viewer's overlay: the run's status and the key list, as two-column texts.

Each text is a pair of columns (``left``, ``right``), one line per row, as
``mujoco.viewer.Handle.set_texts`` draws them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cocarry.live.inputs import BINDINGS, Intention


@dataclass(frozen=True)
class Status:
    """What the overlay shows of a live run.

    Attributes:
        time_s: Simulated time [s].
        tick: Control ticks so far [-].
        state: The FSM's state.
        role: The robot's role.
        f_world_partner_n: The partner's horizontal force on the object, world frame [N].
        f_world_drag_n: The mouse's (or script's) drag on the object, world frame [N].
        intention: The person's walking intention.
        slack_ms: Time the last tick had to spare before it was due [ms] (negative: late).
    """

    time_s: float
    tick: int
    state: str
    role: str
    f_world_partner_n: np.ndarray
    f_world_drag_n: np.ndarray
    intention: Intention
    slack_ms: float | None


def status_text(s: Status) -> tuple[str, str]:
    """The status block: interaction force, role, FSM state, step count and more."""
    fx, fy = (float(v) for v in s.f_world_partner_n[:2])
    rows = [
        ("interaction force", f"{np.hypot(fx, fy):5.1f} N  (x {fx:+5.1f}, y {fy:+5.1f})"),
        ("role", s.role),
        ("FSM state", s.state),
        ("step", f"{s.tick}  (t = {s.time_s:6.2f} s)"),
        ("your walk", s.intention.describe()),
        ("drag on object", f"{float(np.linalg.norm(s.f_world_drag_n[:3])):5.1f} N"),
    ]
    if s.slack_ms is not None:
        rows.append(("real-time slack", f"{s.slack_ms:+6.1f} ms"))
    return "\n".join(r[0] for r in rows), "\n".join(r[1] for r in rows)


def keys_text() -> tuple[str, str]:
    """The key list (:data:`cocarry.live.inputs.BINDINGS`), and the mouse."""
    rows = [(b.key, b.text) for b in BINDINGS]
    rows.append(("Ctrl+right drag", "drag the selected body (double-click: select)"))
    return "\n".join(r[0] for r in rows), "\n".join(r[1] for r in rows)
