"""The carrying layer: taxonomy, scenarios, the carrying FSM and the grasp feasibility check.

Pure data and logic: no simulator import. The closed-loop runner reads a
:class:`Scenario`, refuses it if :func:`require_feasible` fails, then drives a
:class:`CarryFsm` with one :class:`SensedState` per control tick.
"""

from cocarry.carry.feasibility import (
    FeasibilityReport,
    FeasibilityTolerances,
    InfeasibleGraspError,
    PostureCheck,
    check_feasibility,
    require_feasible,
)
from cocarry.carry.fsm import (
    STATE_SPECS,
    TRANSITIONS,
    WBC_PROBLEMS,
    CarryFsm,
    CarryState,
    FsmOutput,
    LogEntry,
    SensedState,
    StateSpec,
    WpgMode,
    WpgRequest,
)
from cocarry.carry.posture_ik import GRASP_FRAMES, IkParameters, IkResult, solve_posture_ik
from cocarry.carry.scenario import (
    EVENTS,
    OBJECT_KINDS,
    Role,
    Scenario,
    ScenarioError,
    load_scenario,
    parse_scenario,
    sample_force,
    sample_path,
    scenario_names,
    shipped_scenario_path,
)
from cocarry.carry.taxonomy import (
    AgentPose,
    GraspType,
    Proximity,
    TaxonomyClass,
    TaxonomyParameters,
    View,
    classify,
)

__all__ = [
    "EVENTS",
    "GRASP_FRAMES",
    "OBJECT_KINDS",
    "STATE_SPECS",
    "TRANSITIONS",
    "WBC_PROBLEMS",
    "AgentPose",
    "CarryFsm",
    "CarryState",
    "FeasibilityReport",
    "FeasibilityTolerances",
    "FsmOutput",
    "GraspType",
    "IkParameters",
    "IkResult",
    "InfeasibleGraspError",
    "LogEntry",
    "PostureCheck",
    "Proximity",
    "Role",
    "Scenario",
    "ScenarioError",
    "SensedState",
    "StateSpec",
    "TaxonomyClass",
    "TaxonomyParameters",
    "View",
    "WpgMode",
    "WpgRequest",
    "check_feasibility",
    "classify",
    "load_scenario",
    "parse_scenario",
    "require_feasible",
    "sample_force",
    "sample_path",
    "scenario_names",
    "shipped_scenario_path",
    "solve_posture_ik",
]
