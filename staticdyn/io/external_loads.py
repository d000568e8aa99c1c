"""OpenSim ExternalLoads: the .xml mapping of data columns to forces on bodies, plus the data.

An ``ExternalForce`` names the body it acts on, the frames its force and point are expressed
in, and three column *identifiers*. OpenSim takes the columns whose labels **start with** an
identifier, in file order, and requires exactly three (``Storage::getColumnIndicesForIdentifier``);
staticdyn additionally requires them to be ``<identifier>x``, ``<identifier>y``,
``<identifier>z`` in that order, so both programs read the same numbers as the same axes.
The torque is expressed in ``force_expressed_in_body`` (as in ``ExternalForce::computeForce``).
A force without a point identifier acts at the origin of ``applied_to_body``.

OpenSim itself interpolates these columns with GCV cubic splines in time
(``ExternalForce::extendConnectToModel``); this module only reads and writes the samples.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import Any
from xml.sax.saxutils import escape, quoteattr

import numpy as np
import pandas as pd

from staticdyn.atomic import atomic_path
from staticdyn.errors import DataError, FileFormatError, UnsupportedModelError, file_reader
from staticdyn.io.storage import read_storage, write_storage

__all__ = [
    "ExternalForce",
    "ExternalLoads",
    "identifier_problem",
    "read_external_loads",
    "write_external_loads",
    "external_loads_to_dict",
    "external_loads_from_dict",
]

EXTERNAL_LOADS_FORMAT = "staticdyn-external-loads"
_AXES = ("x", "y", "z")


@dataclass(frozen=True)
class ExternalForce:
    """One OpenSim ExternalForce: which columns push on which body, expressed where.

    Attributes
    ----------
    name : str
        Force name (unique within its ExternalLoads), e.g. ``"right"``.
    applied_to_body : str
        Body the force and torque act on, e.g. ``"calcn_r"``.
    force_expressed_in_body : str
        Frame of the force and torque vectors (``"ground"`` by default).
    point_expressed_in_body : str
        Frame of the point of application (``"ground"`` by default).
    force_identifier, point_identifier, torque_identifier : str
        Column prefixes, e.g. ``"ground_force_v"`` → ``ground_force_vx/vy/vz``; ``""`` when
        the force has no such component.
    """

    name: str
    applied_to_body: str
    force_expressed_in_body: str = "ground"
    point_expressed_in_body: str = "ground"
    force_identifier: str = ""
    point_identifier: str = ""
    torque_identifier: str = ""

    def __post_init__(self) -> None:
        for field_name in ("name", "applied_to_body", "force_expressed_in_body",
                           "point_expressed_in_body", "force_identifier", "point_identifier",
                           "torque_identifier"):
            value = getattr(self, field_name)
            if not isinstance(value, str):
                raise DataError(f"ExternalForce {self.name!r}: {field_name} must be a string, "
                                f"got {value!r}")
            object.__setattr__(self, field_name, value.strip())
        if not self.name:
            raise DataError("ExternalForce: empty name")
        if not self.applied_to_body:
            raise DataError(f"ExternalForce {self.name!r}: empty applied_to_body")
        if not self.force_expressed_in_body or not self.point_expressed_in_body:
            raise DataError(f"ExternalForce {self.name!r}: empty force/point_expressed_in_body")
        if not self.force_identifier and not self.torque_identifier:
            raise DataError(f"ExternalForce {self.name!r}: neither force_identifier nor "
                            "torque_identifier is set (OpenSim rejects this too)")
        if self.point_identifier and not self.force_identifier:
            raise DataError(f"ExternalForce {self.name!r}: point_identifier without "
                            "force_identifier (OpenSim rejects this too)")

    @property
    def applies_force(self) -> bool:
        """True when the force has a force identifier."""
        return bool(self.force_identifier)

    @property
    def specifies_point(self) -> bool:
        """True when the point of application comes from data (else: body origin)."""
        return bool(self.point_identifier)

    @property
    def applies_torque(self) -> bool:
        """True when the force has a torque identifier."""
        return bool(self.torque_identifier)

    def identifiers(self) -> dict[str, str]:
        """The non-empty identifiers by kind (``force``, ``point``, ``torque``)."""
        found = {"force": self.force_identifier, "point": self.point_identifier,
                 "torque": self.torque_identifier}
        return {kind: identifier for kind, identifier in found.items() if identifier}


def identifier_problem(labels: list[str], identifier: str) -> str | None:
    """Why ``identifier`` does not select the columns ``<identifier>x/y/z``, or None.

    Parameters
    ----------
    labels : list of str
        Column labels of the data, ``time`` included (OpenSim matches prefixes over all).
    identifier : str
        Column prefix, non-empty.

    Returns
    -------
    str or None
        A sentence naming the missing or extra columns; None when the data fit.
    """
    wanted = [identifier + axis for axis in _AXES]
    missing = [label for label in wanted if label not in labels]
    if missing:
        return f"missing column(s) {missing}"
    matching = [label for label in labels if label.startswith(identifier)]
    if matching != wanted:
        return (f"OpenSim takes every column starting with {identifier!r} in file order, here "
                f"{matching}, and would not read {wanted} as x, y, z")
    return None


@dataclass(frozen=True, eq=False)
class ExternalLoads:
    """External forces (ground reactions) with their sampled data.

    Attributes
    ----------
    forces : tuple of ExternalForce
        Enabled forces, in file order.
    data : pandas.DataFrame
        (n_rows, n_columns): ``time`` (s) and the identifier columns; forces in N, points in
        m, torques in N m (OpenSim's convention; nothing is converted).
    source : str or None
        The file this came from, for messages.
    """

    forces: tuple[ExternalForce, ...]
    data: pd.DataFrame
    source: str | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "forces", tuple(self.forces))
        where = self.source or "ExternalLoads"
        names = [force.name for force in self.forces]
        duplicates = sorted({name for name in names if names.count(name) > 1})
        if duplicates:
            raise DataError(f"{where}: duplicate ExternalForce names {duplicates}")
        if not isinstance(self.data, pd.DataFrame) or "time" not in self.data.columns:
            raise DataError(f"{where}: data must be a DataFrame with a 'time' column")
        labels = [str(label) for label in self.data.columns]
        for force in self.forces:
            for kind, identifier in force.identifiers().items():
                problem = identifier_problem(labels, identifier)
                if problem:
                    raise DataError(f"{where}: ExternalForce {force.name!r} {kind}_identifier "
                                    f"{identifier!r}: {problem}")

    @property
    def names(self) -> tuple[str, ...]:
        """Force names, in order."""
        return tuple(force.name for force in self.forces)

    @property
    def time(self) -> np.ndarray:
        """(n_rows,) s, sample times of the data."""
        return self.data["time"].to_numpy(dtype=np.float64)

    def get(self, name: str) -> ExternalForce:
        """The ExternalForce called ``name``; DataError listing the names if there is none."""
        for force in self.forces:
            if force.name == name:
                return force
        raise DataError(f"{self.source or 'ExternalLoads'}: no ExternalForce {name!r}; "
                        f"available: {list(self.names)}")

    def stacked(self, identifiers: list[str] | tuple[str, ...]) -> np.ndarray:
        """(n_rows, 3 k): the x, y, z columns of each of the k ``identifiers``, side by side
        (one table lookup for all)."""
        return self.data[[identifier + axis for identifier in identifiers
                          for axis in _AXES]].to_numpy(dtype=np.float64)

    def _columns(self, identifier: str) -> np.ndarray:
        return self.stacked([identifier])

    def force(self, name: str) -> np.ndarray:
        """(n_rows, 3) N, force in ``force_expressed_in_body``; zeros if it applies none."""
        force = self.get(name)
        if not force.applies_force:
            return np.zeros((len(self.data), 3))
        return self._columns(force.force_identifier)

    def point(self, name: str) -> np.ndarray:
        """(n_rows, 3) m, point of application in ``point_expressed_in_body``.

        Raises
        ------
        DataError
            If the force has no point identifier: OpenSim then applies it at the origin of
            ``applied_to_body``, which depends on the model's pose, not on this data.
        """
        force = self.get(name)
        if not force.specifies_point:
            raise DataError(f"{self.source or 'ExternalLoads'}: ExternalForce {name!r} has no "
                            f"point_identifier; it acts at the origin of {force.applied_to_body!r}")
        return self._columns(force.point_identifier)

    def torque(self, name: str) -> np.ndarray:
        """(n_rows, 3) N m, torque in ``force_expressed_in_body``; zeros if none."""
        force = self.get(name)
        if not force.applies_torque:
            return np.zeros((len(self.data), 3))
        return self._columns(force.torque_identifier)


# --------------------------------------------------------------------------------------------
# XML
# --------------------------------------------------------------------------------------------


def _parse_xml(path: Path) -> ET.Element:
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such file")
    try:
        return ET.parse(path).getroot()
    except ET.ParseError as error:
        line, column = error.position
        raise FileFormatError(f"{path}: malformed XML at line {line}, column {column} ({error})",
                              path=path, line=line) from None


def _text(element: ET.Element, tag: str, default: str = "") -> str:
    child = element.find(tag)
    if child is None or child.text is None:
        return default
    return child.text.strip()


def _boolean(path: Path, where: str, element: ET.Element, tag: str) -> bool | None:
    child = element.find(tag)
    if child is None or child.text is None or not child.text.strip():
        return None
    value = child.text.strip().lower()
    if value in ("true", "1"):
        return True
    if value in ("false", "0"):
        return False
    raise FileFormatError(f"{path}: {where}: <{tag}> {child.text.strip()!r} is not true/false",
                          path=path, item=f"{where}/{tag}")


def document_version(path: Path, root: ET.Element) -> int | None:
    """The ``Version`` attribute of an ``OpenSimDocument`` root, or None if absent."""
    version = root.get("Version")
    if version is None:
        return None
    try:
        return int(version.strip())
    except ValueError:
        raise FileFormatError(f"{path}: OpenSimDocument Version={version!r} is not an integer",
                              path=path, item="Version") from None


def _is_enabled(path: Path, where: str, element: ET.Element) -> bool:
    """OpenSim < 4: ``isDisabled``; OpenSim 4: ``appliesForce`` (either may be present)."""
    disabled = _boolean(path, where, element, "isDisabled")
    applies = _boolean(path, where, element, "appliesForce")
    if applies is not None:
        return applies
    return not disabled if disabled is not None else True


def _document_element(path: Path, root: ET.Element, tag: str) -> tuple[ET.Element, int | None]:
    if root.tag == tag:
        return root, None
    if root.tag != "OpenSimDocument":
        raise FileFormatError(f"{path}: root element <{root.tag}>, expected <OpenSimDocument> "
                              f"or <{tag}>", path=path, item=root.tag)
    element = root.find(tag)
    if element is None:
        children = [child.tag for child in root]
        raise FileFormatError(f"{path}: no <{tag}> inside <OpenSimDocument> (found {children})",
                              path=path, item=tag)
    return element, document_version(path, root)


@file_reader
def read_external_loads(xml_path: str | Path,
                        data_path: str | Path | None = None) -> ExternalLoads:
    """Read an OpenSim ExternalLoads .xml file and its data file.

    Parameters
    ----------
    xml_path : str or Path
        ExternalLoads file, OpenSim 3 (``Version="20302"``, ``isDisabled``) or 4
        (``Version="40000"``, ``appliesForce``) format; text values may carry white space.
    data_path : str or Path, optional
        Data file to use instead of ``<datafile>``. By default ``<datafile>`` is taken relative
        to the directory of ``xml_path`` (OpenSim first tries the current directory, which
        can silently pick another file of the same name).

    Returns
    -------
    ExternalLoads
        Enabled forces (disabled ones are dropped) and the data read by
        :func:`~staticdyn.io.storage.read_storage`.

    Raises
    ------
    FileNotFoundError
        If the xml or the data file does not exist.
    FileFormatError
        Malformed XML, missing ``<ExternalLoads>`` or ``<datafile>``, an ExternalForce
        without a name, body or identifier, or identifier columns missing from the data (the
        message names the xml, the force and the column), or any data-file problem.
    UnsupportedModelError
        An element other than ExternalForce in ``<objects>``, or a pre-2.3 document
        (PrescribedForce based).
    """
    xml_path = Path(xml_path)
    root = _parse_xml(xml_path)
    loads_element, version = _document_element(xml_path, root, "ExternalLoads")
    if version is not None and version < 20301:
        raise UnsupportedModelError(f"{xml_path}: OpenSimDocument Version={version} predates "
                                    "ExternalForce (PrescribedForce based); re-save it with "
                                    "OpenSim 3.3 or later")
    objects = loads_element.find("objects")
    forces: list[ExternalForce] = []
    for element in list(objects) if objects is not None else []:
        name = (element.get("name") or "").strip()
        if element.tag != "ExternalForce":
            raise UnsupportedModelError(f"{xml_path}: <{element.tag} name={name!r}> in "
                                        "ExternalLoads is not supported (only ExternalForce)")
        where = f"ExternalForce {name!r}"
        if not name:
            raise FileFormatError(f"{xml_path}: an ExternalForce has no name attribute",
                                  path=xml_path, item="ExternalForce")
        if not _is_enabled(xml_path, where, element):
            continue
        try:
            forces.append(ExternalForce(
                name=name,
                applied_to_body=_text(element, "applied_to_body"),
                force_expressed_in_body=_text(element, "force_expressed_in_body", "ground"),
                point_expressed_in_body=_text(element, "point_expressed_in_body", "ground"),
                force_identifier=_text(element, "force_identifier"),
                point_identifier=_text(element, "point_identifier"),
                torque_identifier=_text(element, "torque_identifier"),
            ))
        except DataError as error:
            raise FileFormatError(f"{xml_path}: {error}", path=xml_path, item=where) from None

    if data_path is None:
        datafile = _text(loads_element, "datafile")
        if not datafile:
            raise FileFormatError(f"{xml_path}: <datafile> is missing or empty", path=xml_path,
                                  item="datafile")
        resolved = Path(datafile)
        data_path = resolved if resolved.is_absolute() else xml_path.parent / resolved
    data_path = Path(data_path)
    if not data_path.is_file():
        raise FileNotFoundError(f"{xml_path}: data file {str(data_path)!r} does not exist")
    data = read_storage(data_path)
    labels = [str(label) for label in data.columns]
    for force in forces:
        for kind, identifier in force.identifiers().items():
            problem = identifier_problem(labels, identifier)
            if problem:
                raise FileFormatError(
                    f"{xml_path}: ExternalForce {force.name!r} {kind}_identifier {identifier!r}: "
                    f"{problem} in data file {data_path}",
                    path=xml_path, item=f"{force.name}/{kind}_identifier",
                )
    try:
        return ExternalLoads(forces=tuple(forces), data=data, source=str(xml_path))
    except DataError as error:  # duplicate ExternalForce names
        raise FileFormatError(str(error), path=xml_path, item="ExternalForce") from None


def _external_loads_xml(loads: ExternalLoads, datafile: str, name: str) -> str:
    lines = ['<?xml version="1.0" encoding="UTF-8" ?>',
             '<OpenSimDocument Version="40000">',
             f"\t<ExternalLoads name={quoteattr(name)}>",
             "\t\t<objects>"]
    for force in loads.forces:
        lines.append(f"\t\t\t<ExternalForce name={quoteattr(force.name)}>")
        lines.append("\t\t\t\t<appliesForce>true</appliesForce>")
        for tag in ("applied_to_body", "force_expressed_in_body", "point_expressed_in_body",
                    "force_identifier", "point_identifier", "torque_identifier"):
            lines.append(f"\t\t\t\t<{tag}>{escape(getattr(force, tag))}</{tag}>")
        lines.append("\t\t\t</ExternalForce>")
    lines += ["\t\t</objects>", "\t\t<groups />", f"\t\t<datafile>{escape(datafile)}</datafile>",
              "\t</ExternalLoads>", "</OpenSimDocument>", ""]
    return "\n".join(lines)


def write_external_loads(loads: ExternalLoads, xml_path: str | Path, data_path: str | Path, *,
                         name: str = "external_loads") -> tuple[Path, Path]:
    """Write the ExternalLoads .xml (OpenSim 4 format) and its data file, each atomically.

    Parameters
    ----------
    loads : ExternalLoads
        Forces and data to write.
    xml_path : str or Path
        Target ExternalLoads file.
    data_path : str or Path
        Target data file (.mot), referenced from the xml by its path relative to the xml's
        directory (run OpenSim from a directory without a file of that relative name, since
        OpenSim looks in the current directory first).
    name : str
        ``name`` attribute of the ``<ExternalLoads>`` element.

    Returns
    -------
    (Path, Path)
        The xml and the data file.

    Raises
    ------
    DataError
        Data that :func:`~staticdyn.io.storage.write_storage` rejects; nothing is written.
    """
    xml_path, data_path = Path(xml_path), Path(data_path)
    datafile = os.path.relpath(data_path.resolve(), xml_path.parent.resolve())
    text = _external_loads_xml(loads, Path(datafile).as_posix(), name)
    write_storage(loads.data, data_path, in_degrees=False, name=data_path.name.replace("=", "_"))
    with atomic_path(xml_path) as temporary:
        temporary.write_text(text, encoding="utf-8", newline="\n")
    return xml_path, data_path


# --------------------------------------------------------------------------------------------
# JSON
# --------------------------------------------------------------------------------------------


def external_loads_to_dict(loads: ExternalLoads, data_file: str) -> dict[str, Any]:
    """The force mapping as a JSON-ready dict (the data are stored separately).

    Parameters
    ----------
    loads : ExternalLoads
        The loads whose mapping to store.
    data_file : str
        Name of the file holding ``loads.data``, recorded in the dict.

    Returns
    -------
    dict
        ``{"format": "staticdyn-external-loads", "version": 1, "data_file": ...,
        "forces": [{"name", "applied_to_body", ...}, ...]}``.
    """
    return {
        "format": EXTERNAL_LOADS_FORMAT,
        "version": 1,
        "data_file": data_file,
        "forces": [
            {field_name: getattr(force, field_name) for field_name in (
                "name", "applied_to_body", "force_expressed_in_body", "point_expressed_in_body",
                "force_identifier", "point_identifier", "torque_identifier")}
            for force in loads.forces
        ],
    }


def external_loads_from_dict(document: dict[str, Any], data: pd.DataFrame,
                             source: str | Path | None = None) -> ExternalLoads:
    """Rebuild ExternalLoads from :func:`external_loads_to_dict` output and the data.

    Parameters
    ----------
    document : dict
        The mapping.
    data : pandas.DataFrame
        (n_rows, n_columns) with ``time`` and the identifier columns.
    source : str or Path, optional
        Where the mapping came from, for messages.

    Raises
    ------
    FileFormatError
        A document of another format, a force entry with unknown or missing fields, or
        identifier columns missing from ``data``.
    """
    where = str(source) if source is not None else "external loads document"
    if not isinstance(document, dict) or document.get("format") != EXTERNAL_LOADS_FORMAT:
        raise FileFormatError(f"{where}: not a {EXTERNAL_LOADS_FORMAT} document",
                              path=source, item="format")
    entries = document.get("forces")
    if not isinstance(entries, list):
        raise FileFormatError(f"{where}: 'forces' must be a list", path=source, item="forces")
    forces = []
    for index, entry in enumerate(entries):
        try:
            forces.append(ExternalForce(**entry))
        except (TypeError, DataError) as error:
            raise FileFormatError(f"{where}: forces[{index}]: {error}", path=source,
                                  item=f"forces[{index}]") from None
    try:
        return ExternalLoads(forces=tuple(forces), data=data,
                             source=str(source) if source is not None else None)
    except DataError as error:
        raise FileFormatError(str(error), path=source, item="forces") from None
