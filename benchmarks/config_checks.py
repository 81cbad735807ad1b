"""Warnings about a run's configuration that a new user trips over (issue 27 item 12).

Each is a line of the run's ``warnings`` (``metrics.json``; kind ``config`` in the sweep's
table) and never changes the run:

- :func:`scenario_plant_warning`: a shipped scenario made for another plant, e.g.
  ``plant=uvms scenario=short`` (the AIAUV's 10 cm offsets and 20 cm sweep on a 0.57 m arm).
  The scenarios a plant was made for are :data:`SCENARIO_PLANT` (conf/scenario/*.yaml's
  headers); a user's own scenario is not checked.
- :func:`tuned_set_warning`: a ``tuned`` gain set with no study of this law behind it. The
  shipped tuned sets come from ``benchmarks/tuned/<plant>-<law>/best.yaml``; a law whose
  config was copied from ``conf/controller/csma.yaml`` inherits CSMA's ``tuned_*`` sets, which
  were tuned for CSMA, not for it.
"""

from __future__ import annotations

from pathlib import Path

import yaml

__all__ = ["SCENARIO_PLANT", "TUNED_DIR", "scenario_plant_warning", "tuned_set_warning",
           "config_warnings"]

#: shipped scenario -> the plant (MJCF file) it was made for
SCENARIO_PLANT = {
    "paper": "mjcf/aiauv/aiauv.xml", "short": "mjcf/aiauv/aiauv.xml",
    "uvms": "mjcf/uvms/uvms.xml", "uvms_short": "mjcf/uvms/uvms.xml",
    "space": "mjcf/space/space.xml", "space_short": "mjcf/space/space.xml",
}
#: where the shipped tuned sets' studies are (benchmarks.tune's outputs, one dir per plant-law)
TUNED_DIR = Path(__file__).resolve().parent / "tuned"


def scenario_plant_warning(container: dict) -> str | None:
    """``config: scenario=short was made for mjcf/aiauv/aiauv.xml, not plant=uvms (...)``, or
    None."""
    scen = (container.get("scenario") or {}).get("name")
    plant = container.get("plant") or {}
    made_for = SCENARIO_PLANT.get(str(scen))
    mjcf = _canonical(plant.get("mjcf"))
    if made_for is None or mjcf == _canonical(made_for):
        return None
    own = [s for s, m in SCENARIO_PLANT.items() if _canonical(m) == mjcf]
    hint = f" (this plant's: {', '.join(f'scenario={s}' for s in own)})" if own else ""
    return (f"config: scenario={scen} was made for {made_for}, not plant={plant.get('name')} "
            f"({plant.get('mjcf')}): its offsets and amplitudes are another plant's{hint}")


def _canonical(mjcf) -> str:
    """An MJCF path as vmsctl resolves it (cwd, then the project root), made absolute."""
    from vmsctl.sim.experiment import resolve_mjcf

    try:
        return str(Path(resolve_mjcf(str(mjcf))).resolve())
    except (ValueError, OSError):  # ConfigError is a ValueError: the path as given
        return str(mjcf)


def tuned_set_warning(container: dict, tuned_dir: Path = TUNED_DIR) -> str | None:
    """``config: gain set tuned_aiauv of controller=mylaw ...`` where a tuned set is selected
    but no study of this law on this plant (``<tuned_dir>/<plant>-<law>/best.yaml`` naming the
    law) made it; None otherwise."""
    ctrl, plant = container.get("controller") or {}, container.get("plant") or {}
    gain_set = str(ctrl.get("gain_set"))
    if not gain_set.startswith("tuned"):
        return None
    law, name = str(ctrl.get("name")), str(plant.get("name"))
    best = tuned_dir / f"{name}-{law}" / "best.yaml"
    try:
        study_law = (yaml.safe_load(best.read_text()) or {}).get("controller")
    except (OSError, yaml.YAMLError):
        study_law = None
    if study_law == law:
        return None
    shown = plant.get("tuned_gain_set") if gain_set == "tuned" else gain_set
    return (f"config: gain set {shown} of controller={law} on plant={name} has no study of "
            f"{law} behind it ({best.relative_to(tuned_dir.parent.parent)} "
            f"{'names controller=' + str(study_law) if study_law else 'missing'}): a set copied "
            "with another law's config (e.g. conf/controller/csma.yaml) was tuned for that law; "
            "run benchmarks.tune.study for this one")


def config_warnings(container: dict) -> list[str]:
    """The lines of :func:`scenario_plant_warning` and :func:`tuned_set_warning` that apply."""
    return [w for w in (scenario_plant_warning(container), tuned_set_warning(container)) if w]
