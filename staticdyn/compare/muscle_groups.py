"""Anderson & Pandy (2001)'s muscle groups (their Fig. 2) and gait2354's muscles in them.

A&P's 3-D model had 54 muscles with their own names (Fig. 2 caption); gait2354 has 54 too,
27 per side, but lumps some of A&P's groups into one muscle (one hamstring, ``bifemlh``; one
vastus, ``vas_int``; no peronei or toe muscles) and splits others (three gluteus medius and
three gluteus maximus portions). :data:`ANDERSON_PANDY_GROUPS` is the mapping the 3-D report
shows and draws (a group's force is the sum of its muscles' forces, drawn over the sum of their
maximum isometric forces). Groups of A&P with no gait2354 muscle are listed in
:data:`ABSENT_GROUPS`; gait2354 muscles with no A&P group have a group of their own, named as
such.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import pandas as pd


@dataclass(frozen=True)
class MuscleGroup:
    """One of A&P's muscle groups (Fig. 2) as gait2354 muscles.

    Attributes
    ----------
    name : A&P's abbreviation (or this project's, for a gait2354 muscle A&P did not group).
    description : A&P's words for the group (Fig. 2 caption).
    muscles : gait2354 muscle names without the side suffix (``_r``/``_l``).
    note : why this mapping, where it is a choice.
    figure : which of A&P's figures shows it: 5 (hip and knee), 6 (ankle), 0 (trunk; A&P
        showed no trunk muscle forces).
    """

    name: str
    description: str
    muscles: tuple[str, ...]
    note: str = ""
    figure: int = 5


ANDERSON_PANDY_GROUPS: tuple[MuscleGroup, ...] = (
    MuscleGroup("ILPSO", "iliopsoas", ("iliacus", "psoas")),
    MuscleGroup("GMAXM", "medial gluteus maximus", ("glut_max2", "glut_max3"),
                "gait2354's middle and inferior portions (medial, to the gluteal tuberosity)"),
    MuscleGroup("GMAXL", "lateral gluteus maximus", ("glut_max1",),
                "gait2354's superior portion (lateral, toward the iliotibial tract)"),
    MuscleGroup("GMEDA", "anterior gluteus medius and minimus", ("glut_med1",)),
    MuscleGroup("GMEDM", "middle gluteus medius (no A&P group)", ("glut_med2",),
                "A&P split gluteus medius into anterior and posterior only"),
    MuscleGroup("GMEDP", "posterior gluteus medius and minimus", ("glut_med3",)),
    MuscleGroup("ADM", "adductor magnus", ("add_mag2",),
                "gait2354 keeps one of gait2392's three portions"),
    MuscleGroup("PECT", "pectineus", ("pect",), "in A&P's model, not in their Fig. 2"),
    MuscleGroup("PIRI", "piriformis", ("peri",), "in A&P's model, not in their Fig. 2"),
    MuscleGroup("QFGEM", "quadratus femoris and gemelli (no A&P group)", ("quad_fem", "gem")),
    MuscleGroup("TFL", "tensor fasciae latae", ("tfl",)),
    MuscleGroup("SAR", "sartorius", ("sar",)),
    MuscleGroup("GRA", "gracilis", ("grac",)),
    MuscleGroup("HAMS", "semimembranosus, semitendinosus, biceps femoris long head",
                ("bifemlh",), "gait2354's one hamstring stands for all three"),
    MuscleGroup("RF", "rectus femoris", ("rect_fem",)),
    MuscleGroup("VAS", "vasti (medialis, intermedius, lateralis)", ("vas_int",),
                "gait2354's one vastus stands for all three"),
    MuscleGroup("BFSH", "biceps femoris short head", ("bifemsh",)),
    MuscleGroup("GAS", "gastrocnemius", ("med_gas",),
                "gait2354's medial head stands for both", 6),
    MuscleGroup("SOL", "soleus", ("soleus",), figure=6),
    MuscleGroup("PFIN", "tibialis posterior, flexor digitorum and hallucis longus",
                ("tib_post",), "gait2354 has tibialis posterior only", 6),
    MuscleGroup("DFIN", "tibialis anterior and extensor hallucis longus", ("tib_ant",),
                "gait2354 has tibialis anterior only", 6),
    MuscleGroup("ERCSPN", "erector spinae", ("ercspn",), figure=0),
    MuscleGroup("EXTOBL", "external abdominal obliques", ("extobl",), figure=0),
    MuscleGroup("INTOBL", "internal abdominal obliques", ("intobl",), figure=0),
)
"""A&P 2001 Fig. 2's groups, gait2354's muscles in each, in the order of A&P's Figs 5–6."""

ABSENT_GROUPS: dict[str, str] = {
    "ADLB": "adductor longus and brevis",
    "PFEV": "peroneus brevis and longus",
    "DFEV": "peroneus tertius and extensor digitorum",
    "FDH": "flexor digitorum and hallucis longus/brevis",
    "EDH": "extensor digitorum and hallucis longus/brevis",
}
"""A&P's groups with no gait2354 muscle."""


def side_groups(muscle_names: Sequence[str], side: str = "r"
                ) -> dict[str, tuple[str, ...]]:
    """``{"<GROUP>_<side>": (muscle_<side>, ...)}`` for the groups whose muscles the model has.

    Raises
    ------
    ValueError
        When a muscle of ``side`` is in no group (the mapping must cover the model).
    """
    names = set(muscle_names)
    groups = {}
    for group in ANDERSON_PANDY_GROUPS:
        members = tuple(f"{m}_{side}" for m in group.muscles if f"{m}_{side}" in names)
        if members:
            groups[f"{group.name}_{side}"] = members
    covered = {m for members in groups.values() for m in members}
    missing = sorted(n for n in names if n.endswith(f"_{side}") and n not in covered)
    if missing:
        raise ValueError(f"muscles in no Anderson & Pandy group: {', '.join(missing)}")
    return groups


def both_sides(muscle_names: Sequence[str]) -> dict[str, tuple[str, ...]]:
    """:func:`side_groups` of the right and the left side together."""
    return {**side_groups(muscle_names, "r"), **side_groups(muscle_names, "l")}


def group_forces(forces: pd.DataFrame, groups: Mapping[str, Sequence[str]]) -> pd.DataFrame:
    """Σ of the members' forces per group (N), group-name columns, ``forces``'s index."""
    return pd.DataFrame({g: forces[list(m)].sum(axis=1) for g, m in groups.items()},
                        index=forces.index)


def group_f0(max_isometric_force: Mapping[str, float],
             groups: Mapping[str, Sequence[str]]) -> dict[str, float]:
    """Σ of the members' maximum isometric forces per group (N)."""
    return {g: float(sum(max_isometric_force[m] for m in members))
            for g, members in groups.items()}


def mapping_table(muscle_names: Sequence[str]) -> pd.DataFrame:
    """The mapping as the report shows it: one row per A&P group (index), with its
    description, gait2354's muscles (or "absent"), A&P's figure and the note."""
    names = {n[:-2] for n in muscle_names if n.endswith("_r")}
    rows = {}
    for group in ANDERSON_PANDY_GROUPS:
        members = [m for m in group.muscles if m in names]
        rows[group.name] = {"description": group.description,
                            "gait2354_muscles": " + ".join(members) if members else "absent",
                            "anderson_pandy_figure": {5: "Fig. 5", 6: "Fig. 6"}.get(
                                group.figure, "—"),
                            "note": group.note}
    for name, description in ABSENT_GROUPS.items():
        rows[name] = {"description": description, "gait2354_muscles": "absent",
                      "anderson_pandy_figure": "—", "note": "no gait2354 muscle"}
    return pd.DataFrame.from_dict(rows, orient="index").rename_axis("group")


__all__ = ["ABSENT_GROUPS", "ANDERSON_PANDY_GROUPS", "MuscleGroup", "both_sides",
           "group_f0", "group_forces", "mapping_table", "side_groups"]
