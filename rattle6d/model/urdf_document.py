"""URDF as a document (yourdfpy): load, validate physically, compose robot + fragments."""

from __future__ import annotations

import copy
from pathlib import Path
from xml.etree import ElementTree

import numpy as np
import yourdfpy

from rattle6d.exceptions import ParameterError, URDFError
from rattle6d.model.parameters import check_physical


def load_document(path: Path, fragment: bool = False) -> yourdfpy.URDF:
    """Load and validate one URDF file.

    Args:
        path: URDF file.
        fragment: A fragment (carriage, payload) may have joints whose parent is a
            link of the robot it attaches to; a full robot must be self-contained.

    Raises:
        URDFError: Missing file, malformed XML, a broken reference or a
            non-physical inertial, with the file and the element named.
    """
    path = Path(path)
    if not path.is_file():
        raise URDFError(f"{path}: URDF file not found")
    try:
        tree = ElementTree.parse(path)
    except ElementTree.ParseError as err:
        raise URDFError(f"{path}: malformed XML ({err})") from None
    check_numbers(path, tree.getroot())
    try:
        doc = yourdfpy.URDF.load(str(path), build_scene_graph=not fragment, load_meshes=False)
    except Exception as err:  # yourdfpy raises assorted types on bad content
        raise URDFError(f"{path}: invalid URDF ({type(err).__name__}: {err})") from None
    if not doc.robot.links:
        raise URDFError(f"{path}: URDF has no <link>")
    check_joint_links(path, doc, fragment)
    for link in doc.robot.links:
        for geom in [*link.collisions, *link.visuals]:
            if geom.geometry is not None and geom.geometry.mesh is not None:
                raise URDFError(
                    f"{path}: link '{link.name}' uses a mesh; rattle6d needs primitive "
                    "shapes (box, cylinder, sphere)"
                )
        check_link_inertial(path, link)
    return doc


def check_joint_links(path: Path, doc: yourdfpy.URDF, fragment: bool) -> None:
    """Joints join links of this file: each child defined here, no link twice a child.

    In a full robot each parent is defined here too; a fragment's may be the robot's.
    """
    links = {link.name for link in doc.robot.links}
    children: set[str] = set()
    for joint in doc.robot.joints:
        if joint.child not in links:
            raise URDFError(
                f"{path}: joint '{joint.name}' has child link '{joint.child}', which this "
                f"file does not define (links: {', '.join(sorted(links))})"
            )
        if joint.child in children:
            raise URDFError(f"{path}: link '{joint.child}' is the child of two joints")
        children.add(joint.child)
        if not fragment and joint.parent not in links:
            raise URDFError(
                f"{path}: joint '{joint.name}' has parent link '{joint.parent}', which this "
                "file does not define"
            )


#: Numeric attributes of URDF elements, and whether they must be > 0.
_NUMERIC = {
    "xyz": False,
    "rpy": False,
    "size": True,
    "radius": True,
    "length": True,
    "value": True,
    "ixx": False,
    "ixy": False,
    "ixz": False,
    "iyy": False,
    "iyz": False,
    "izz": False,
    "lower": False,
    "upper": False,
    "effort": False,
    "velocity": False,
}


def check_numbers(path: Path, root: ElementTree.Element) -> None:
    """Every numeric attribute is a finite number (sizes and masses > 0).

    Raises:
        URDFError: Naming the element, the attribute and its value.
    """
    for element in root.iter():
        for key, text in element.attrib.items():
            if key not in _NUMERIC:
                continue
            try:
                values = [float(v) for v in text.split()]
            except ValueError:
                values = []
            where = f'{path}: <{element.tag} {key}="{text}">'
            if not values or not all(np.isfinite(values)):
                raise URDFError(f"{where} must hold finite numbers")
            if _NUMERIC[key] and not all(v > 0 for v in values):
                raise URDFError(f"{where} must be > 0")


def check_link_inertial(path: Path, link: yourdfpy.Link) -> None:
    """Raise :class:`URDFError` if a link's <inertial> is not a real rigid body."""
    inertial = link.inertial
    if inertial is None:
        return
    where = f"{path}: link '{link.name}' <inertial>"
    mass = inertial.mass if inertial.mass is not None else float("nan")
    inertia = inertial.inertia if inertial.inertia is not None else np.full((3, 3), np.nan)
    try:
        check_physical(float(mass), np.asarray(inertia), where)
    except ParameterError as err:
        raise URDFError(str(err)) from None


def compose(robot: yourdfpy.URDF, fragments: list[tuple[Path, yourdfpy.URDF]]) -> str:
    """Attach fragments to a robot document and return the combined URDF XML.

    Every joint of a fragment whose parent is not in the fragment must name a
    link of the robot (or of an earlier fragment).

    Raises:
        URDFError: Unknown parent link, or a link name used twice.
    """
    combined = copy.deepcopy(robot.robot)
    names = {link.name for link in combined.links}
    for path, frag in fragments:
        own = {link.name for link in frag.robot.links}
        clash = own & names
        if clash:
            raise URDFError(f"{path}: link name(s) {sorted(clash)} already exist in the robot")
        for joint in frag.robot.joints:
            if joint.parent not in own and joint.parent not in names:
                raise URDFError(
                    f"{path}: joint '{joint.name}' attaches to unknown link '{joint.parent}'; "
                    f"known links: {', '.join(sorted(names))}"
                )
        combined.links += copy.deepcopy(frag.robot.links)
        combined.joints += copy.deepcopy(frag.robot.joints)
        names |= own
    doc = yourdfpy.URDF(robot=combined, build_scene_graph=False, load_meshes=False)
    return doc.write_xml_string().decode()
