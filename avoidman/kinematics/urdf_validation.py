"""URDF files checked before Pinocchio sees them: the tree, the numbers, limits, axes and mimics."""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path

from lxml import etree

from ..errors import RobotLoadError

#: Largest URDF file read (bytes). Real arms are well below 1 MB; meshes live in other files.
MAX_URDF_BYTES = 50_000_000
#: Most links a URDF may have (a humanoid has about a hundred).
MAX_URDF_LINKS = 5_000
#: Joint types of the URDF specification, and those that move.
JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")
MOVING_TYPES = ("revolute", "continuous", "prismatic", "floating", "planar")
#: Smallest accepted norm of a joint axis (URDF axes need not be unit vectors).
MIN_AXIS_NORM = 1e-9

_PARSER = etree.XMLParser(
    resolve_entities=False, no_network=True, huge_tree=False, remove_comments=True
)


@dataclass(frozen=True)
class UrdfMimic:
    """A ``<mimic>`` element: this joint follows ``joint`` as ``multiplier · q + offset``."""

    joint: str
    multiplier: float
    offset: float


@dataclass(frozen=True)
class UrdfJoint:
    """One ``<joint>`` as read from the file (limits ``None`` where the file gives none).

    ``problem`` says what makes its limits unusable for a joint of the arm (lower ≥ upper, a
    zero velocity limit); such a joint is refused on the chain and harmless off it, where it is
    locked.
    """

    name: str
    type: str
    parent: str
    child: str
    axis: tuple[float, float, float]
    lower: float | None = None
    upper: float | None = None
    velocity: float | None = None
    mimic: UrdfMimic | None = None
    problem: str | None = None

    @property
    def moves(self) -> bool:
        """Whether the joint has a degree of freedom (every type but ``fixed``)."""
        return self.type != "fixed"


@dataclass(frozen=True)
class UrdfTree:
    """The kinematic tree of a checked URDF: links, joints by name, the root link.

    Every link but the root has exactly one parent joint and every link is reached from the
    root, so walking down from the root visits each link once.
    """

    name: str
    source: str
    root: str
    links: tuple[str, ...]
    joints: dict[str, UrdfJoint]
    _children: dict[str, tuple[str, ...]] = field(repr=False, compare=False)
    _parent: dict[str, str] = field(repr=False, compare=False)

    def __repr__(self) -> str:
        moving = sum(j.moves for j in self.joints.values())
        return (
            f"UrdfTree(name={self.name!r}, root={self.root!r}, links={len(self.links)}, "
            f"joints={len(self.joints)}, moving={moving})"
        )

    def child_joints(self, link: str) -> tuple[UrdfJoint, ...]:
        """The joints whose parent is ``link``, in file order."""
        return tuple(self.joints[name] for name in self._children.get(link, ()))

    def parent_joint(self, link: str) -> UrdfJoint | None:
        """The joint whose child is ``link`` (``None`` for the root)."""
        name = self._parent.get(link)
        return None if name is None else self.joints[name]

    def path_to(self, link: str) -> list[UrdfJoint]:
        """Every joint from the root down to ``link``, in order from the root."""
        path = []
        joint = self.parent_joint(link)
        while joint is not None:
            path.append(joint)
            joint = self.parent_joint(joint.parent)
        return path[::-1]

    def subtree(self, link: str) -> list[str]:
        """``link`` and every link below it, depth first in file order."""
        out, stack = [], [link]
        while stack:
            current = stack.pop()
            out.append(current)
            stack.extend(reversed([j.child for j in self.child_joints(current)]))
        return out

    def moving_below(self) -> dict[str, bool]:
        """Per link, whether any joint below it moves (one pass up from the leaves)."""
        below = dict.fromkeys(self.links, False)
        for link in reversed(self.subtree(self.root)):
            joint = self.parent_joint(link)
            if joint is not None and (joint.moves or below[link]):
                below[joint.parent] = True
        return below

    def check_chain(self, names, ee: str) -> None:
        """Refuse what the arm's chain to ``ee`` (joints ``names``) cannot have.

        A chain joint with unusable limits (lower ≥ upper, zero velocity limit) or with a
        ``<mimic>`` is refused: avoidman treats the chain's joints as independent. Joints off
        the chain are locked at their neutral value, so their limits and mimics do not matter,
        except a mimic of a chain joint: its locked body would not follow, and that is refused.

        Raises:
            RobotLoadError: the first such joint, with its problem.
        """
        names = set(names)
        for joint in self.joints.values():
            if joint.name in names and joint.problem is not None:
                problem = f"joint {joint.name!r} (on the chain to {ee!r}): {joint.problem}"
            elif joint.mimic is None:
                continue
            elif joint.name in names:
                problem = (
                    f"joint {joint.name!r} on the chain to {ee!r} mimics {joint.mimic.joint!r} "
                    "(<mimic>): avoidman treats the chain's joints as independent and does not "
                    "support mimic joints on it"
                )
            elif joint.mimic.joint in names:
                problem = (
                    f"joint {joint.name!r}, off the chain to {ee!r} and so locked, mimics the "
                    f"chain joint {joint.mimic.joint!r} (<mimic>): its body would not follow; "
                    "avoidman does not support this"
                )
            else:
                continue
            raise RobotLoadError(problem, source=self.source)

    def default_ee(self) -> str:
        """The end-effector link when none is named: the one leaf after the last moving joint.

        Walk down from the root while exactly one branch holds moving joints. Where the moving
        joints end, the link there and the links fixed below it must end in one leaf link: that
        leaf is the end-effector.

        Raises:
            RobotLoadError: the tree branches into several moving branches (e.g. an arm with
                a gripper's fingers), or the last moving joint carries several leaf links
                (e.g. a flange and a tool frame); the message names them, pass ``ee_frame``.
                Also a tree with no moving joint.
        """
        link = self.root
        below = self.moving_below()
        while True:
            branches = [j for j in self.child_joints(link) if j.moves or below[j.child]]
            if len(branches) > 1:
                described = "; ".join(
                    f"{j.name} → {', '.join(self._leaves(j.child, most=4))}" for j in branches
                )
                raise RobotLoadError(
                    f"the tree branches at link {link!r} into {len(branches)} moving branches "
                    f"({described}) and no ee_frame was given; pass ee_frame= naming the "
                    f"end-effector, e.g. one of the end frames: "
                    f"{', '.join(self._leaves(link, most=12))}",
                    source=self.source,
                )
            if not branches:
                break
            link = branches[0].child
        if link == self.root:
            raise RobotLoadError(
                "the URDF has no moving joint (fixed joints only): it is not an arm",
                source=self.source,
            )
        leaves = self._leaves(link)
        if len(leaves) > 1:
            raise RobotLoadError(
                f"the last moving joint {self.parent_joint(link).name!r} carries {len(leaves)} "
                f"end frames ({', '.join(leaves)}) and no ee_frame was given; pass ee_frame= "
                "naming the end-effector",
                source=self.source,
            )
        return leaves[0]

    def _leaves(self, link: str, most: int | None = None) -> list[str]:
        leaves = [name for name in self.subtree(link) if not self.child_joints(name)]
        if most is not None and len(leaves) > most:
            return [*leaves[:most], f"… {len(leaves) - most} more"]
        return leaves


def read_urdf(path: str | os.PathLike) -> tuple[str, UrdfTree]:
    """Read and check a URDF file; return its text (to hand to Pinocchio) and its tree.

    Raises:
        RobotLoadError: a missing, unreadable, oversized, non-XML or invalid file (see
            :func:`validate_urdf`), a directory, device or pipe; the message names the file
            and the problem.
    """
    file = Path(path).expanduser()
    source = os.fspath(file)
    if not file.exists():
        raise RobotLoadError("URDF file not found", source=source)
    if file.is_dir():
        raise RobotLoadError("is a directory, not a URDF file", source=source)
    if not file.is_file():
        raise RobotLoadError("is not a regular file (a device, pipe or socket)", source=source)
    try:
        size = file.stat().st_size
        if size > MAX_URDF_BYTES:
            raise RobotLoadError(
                f"the file has {size} bytes, beyond the bound of {MAX_URDF_BYTES} bytes for a URDF",
                source=source,
            )
        data = file.read_bytes()
    except OSError as error:
        problem = f"cannot read the file: {error.strerror or error}"
        raise RobotLoadError(problem, source=source) from None
    tree = validate_urdf(data, source)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        # lxml read the declared encoding; hand Pinocchio the same document in UTF-8.
        text = etree.tostring(etree.fromstring(data, _PARSER), encoding="unicode")
    return text, tree


def validate_urdf(document: str | bytes, source: str = "<urdf>") -> UrdfTree:
    """Check a URDF document and return its kinematic tree.

    Refused here (docs/theory.md §8): a document that is not XML, has no ``<robot>`` root or
    is xacro; unnamed or duplicate links and joints, more than :data:`MAX_URDF_LINKS` links;
    a joint naming a missing link or its own child as parent, an unknown joint type, a link
    with two parent joints, several root links, a cycle; an ``<origin>`` attribute that is not
    three finite numbers; the axis of a revolute, continuous, prismatic or planar joint that is
    not three finite numbers of norm ≥ :data:`MIN_AXIS_NORM`; a revolute or prismatic joint
    without ``<limit>`` or velocity; any limit that is not a finite number, a negative velocity
    limit; a ``<mimic>`` naming itself, no joint or a fixed joint; a negative mass.

    Recorded on the joint (``UrdfJoint.problem``) and refused by :meth:`UrdfTree.check_chain`
    only for joints of the arm's chain: lower > upper, lower == upper (also by the URDF's
    default of 0 for both), a zero velocity limit. A continuous joint needs no position
    limits; where it gives no velocity limit, its velocity is unlimited (the URDF
    specification's meaning).

    Args:
        document: the URDF text or bytes.
        source: what to call it in messages (the file name).

    Raises:
        RobotLoadError: the first problem found, with ``source`` and what is wrong.
    """

    def fail(problem: str):
        return RobotLoadError(problem, source=source)

    if isinstance(document, str):
        document = document.encode("utf-8")
    if not document.strip():
        raise fail("the file is empty")
    try:
        root = etree.fromstring(document, _PARSER)
    except etree.XMLSyntaxError as error:
        raise fail(f"not a well-formed XML document: {error}") from None
    if root is None:
        raise fail("not a well-formed XML document")
    if _is_xacro(root):
        raise fail(
            "a xacro file, not a URDF (xacro elements or ${...} expressions): expand it first "
            "(xacro file.urdf.xacro > file.urdf)"
        )
    if root.tag != "robot":
        raise fail(f"the root element is <{root.tag}>, a URDF needs <robot>")
    for origin in root.iter("origin"):
        owner = origin.getparent()
        where = (
            f"<{owner.tag} name={owner.get('name')!r}>"
            if owner.get("name")
            else (f"an <origin> inside <{owner.tag}>")
        )
        for attribute in ("xyz", "rpy"):
            if origin.get(attribute) is not None:
                _numbers(origin.get(attribute), 3, f"{where}: <origin {attribute}=...>", fail)
    links = _links(root, fail)
    joints = _joints(root, set(links), fail)
    parent_of: dict[str, str] = {}
    children: dict[str, list[str]] = {}
    for joint in joints.values():
        if joint.child in parent_of:
            raise fail(
                f"link {joint.child!r} has two parent joints, {parent_of[joint.child]!r} and "
                f"{joint.name!r} (a URDF is a tree: each link has one parent)"
            )
        parent_of[joint.child] = joint.name
        children.setdefault(joint.parent, []).append(joint.name)
    roots = [name for name in links if name not in parent_of]
    if len(roots) > 1:
        raise fail(
            f"{len(roots)} root links ({', '.join(roots[:10])}): a URDF has exactly one link "
            "that is no joint's child; connect the others with joints"
        )
    reached = set()
    stack = list(roots)
    while stack:
        link = stack.pop()
        reached.add(link)
        stack.extend(joints[name].child for name in children.get(link, ()))
    unreached = [name for name in links if name not in reached]
    if unreached:
        cycle = _cycle(unreached[0], parent_of, joints)
        raise fail(f"joints {', '.join(cycle)} form a cycle (a URDF is a tree)")
    for joint in joints.values():
        if joint.mimic is None:
            continue
        if joint.mimic.joint == joint.name:
            raise fail(f"joint {joint.name!r}: <mimic> names the joint itself")
        if joint.mimic.joint not in joints:
            raise fail(
                f"joint {joint.name!r}: <mimic joint={joint.mimic.joint!r}> names no joint "
                "of the file"
            )
        if not joints[joint.mimic.joint].moves:
            raise fail(
                f"joint {joint.name!r}: <mimic joint={joint.mimic.joint!r}> names a fixed joint"
            )
    return UrdfTree(
        name=root.get("name") or "",
        source=source,
        root=roots[0],
        links=tuple(links),
        joints=joints,
        _children={k: tuple(v) for k, v in children.items()},
        _parent=parent_of,
    )


def _is_xacro(root) -> bool:
    """Whether the document still holds xacro elements or ``${...}`` / ``$(...)`` expressions."""
    for element in root.iter():
        if isinstance(element.tag, str) and "xacro" in element.tag:
            return True
        if any("${" in value or "$(" in value for value in element.attrib.values()):
            return True
    return False


def _named(root, tag: str, fail):
    """``(name, element)`` of every ``<tag>``, refusing unnamed, duplicate or too many."""
    seen: set[str] = set()
    for element in root.findall(tag):
        name = element.get("name")
        if not name:
            raise fail(f"a <{tag}> without a name (line {element.sourceline})")
        if name in seen:
            raise fail(f"two {tag}s named {name!r}")
        seen.add(name)
        if len(seen) > MAX_URDF_LINKS:
            raise fail(f"more than {MAX_URDF_LINKS} <{tag}> elements, beyond the bound for a URDF")
        yield name, element


def _links(root, fail) -> list[str]:
    links: list[str] = []
    for name, element in _named(root, "link", fail):
        links.append(name)
        for mass in element.iterfind("inertial/mass"):
            value = _numbers(mass.get("value"), 1, f"link {name!r}: <mass value=...>", fail)[0]
            if value < 0:
                raise fail(f"link {name!r}: <mass value={mass.get('value')!r}> is negative")
    if not links:
        raise fail("the <robot> has no <link>")
    return links


def _joints(root, links: set[str], fail) -> dict[str, UrdfJoint]:
    return {
        name: _joint(element, name, links, fail) for name, element in _named(root, "joint", fail)
    }


def _joint(element, name: str, links: set[str], fail) -> UrdfJoint:
    kind = element.get("type")
    if kind not in JOINT_TYPES:
        raise fail(
            f"joint {name!r}: type {kind!r} is not a URDF joint type ({', '.join(JOINT_TYPES)})"
        )
    ends = {}
    for end in ("parent", "child"):
        tag = element.find(end)
        link = None if tag is None else tag.get("link")
        if not link:
            raise fail(f"joint {name!r}: no <{end} link=...>")
        if link not in links:
            raise fail(f"joint {name!r}: {end} link {link!r} is not a <link> of the file")
        ends[end] = link
    if ends["parent"] == ends["child"]:
        raise fail(f"joint {name!r}: link {ends['child']!r} is its own parent")
    axis = (1.0, 0.0, 0.0)  # the URDF default
    tag = element.find("axis")
    if tag is not None and kind not in ("fixed", "floating"):
        axis = tuple(_numbers(tag.get("xyz"), 3, f"joint {name!r}: <axis xyz=...>", fail))
        norm = math.sqrt(sum(a * a for a in axis))
        if norm < MIN_AXIS_NORM:
            raise fail(
                f"joint {name!r}: <axis xyz={tag.get('xyz')!r}> is not a direction (norm "
                f"{norm:.3g}); the joint would move nothing"
            )
    lower = upper = velocity = None
    limit = element.find("limit")
    if limit is not None:
        values = {}
        for attribute in ("lower", "upper", "velocity", "effort"):
            text = limit.get(attribute)
            if text is not None:
                what = f"joint {name!r}: <limit {attribute}=...>"
                values[attribute] = _numbers(text, 1, what, fail)[0]
            elif attribute in ("velocity", "effort"):
                raise fail(f"joint {name!r}: <limit> has no {attribute} (the URDF requires one)")
        if kind != "fixed":
            lower, upper, velocity = (values.get(k) for k in ("lower", "upper", "velocity"))
    if kind in ("revolute", "prismatic"):
        if limit is None:
            raise fail(
                f"joint {name!r}: a {kind} joint needs a <limit> (use type 'continuous' for a "
                "revolute joint without position limits)"
            )
        lower = 0.0 if lower is None else lower  # the URDF defaults
        upper = 0.0 if upper is None else upper
    if velocity is not None and velocity < 0:
        raise fail(f"joint {name!r}: <limit velocity={velocity:g}> is negative")
    problem = _limit_problem(element, kind, lower, upper, velocity)
    mimic = None
    tag = element.find("mimic")
    if tag is not None:
        if not tag.get("joint"):
            raise fail(f"joint {name!r}: <mimic> without joint=...")
        numbers = {}
        for attribute, default in (("multiplier", 1.0), ("offset", 0.0)):
            text = tag.get(attribute)
            what = f"joint {name!r}: <mimic {attribute}=...>"
            numbers[attribute] = default if text is None else _numbers(text, 1, what, fail)[0]
        mimic = UrdfMimic(tag.get("joint"), numbers["multiplier"], numbers["offset"])
    return UrdfJoint(
        name=name,
        type=kind,
        parent=ends["parent"],
        child=ends["child"],
        axis=axis,
        lower=lower,
        upper=upper,
        velocity=velocity,
        mimic=mimic,
        problem=problem,
    )


def _limit_problem(element, kind, lower, upper, velocity) -> str | None:
    """What makes the joint's limits unusable on an arm's chain, or ``None``."""
    if kind in ("revolute", "prismatic"):
        if lower > upper:
            return f"<limit> lower {lower:g} > upper {upper:g}"
        if lower == upper:
            limit = element.find("limit")
            given = limit.get("lower") is not None and limit.get("upper") is not None
            note = "" if given else " (lower/upper default to 0)"
            return (
                f"<limit> lower == upper == {lower:g}{note}: the joint cannot move; make it "
                "'fixed', give it a range, or (revolute) make it 'continuous'"
            )
    if velocity == 0 and kind != "fixed":
        return "<limit velocity=0>: a velocity limit of zero holds the joint still"
    return None


def _numbers(text: str | None, count: int, what: str, fail) -> list[float]:
    """``count`` finite numbers separated by spaces, or the error naming ``what``."""
    expected = "a finite number" if count == 1 else f"{count} finite numbers"
    if text is None:
        raise fail(f"{what} is missing; expected {expected}")
    tokens = text.split()
    try:
        values = [float(token) for token in tokens if "_" not in token]
    except ValueError:
        values = []
    if len(values) != count or len(tokens) != count or not all(map(math.isfinite, values)):
        raise fail(f"{what} is {text!r}; expected {expected}")
    return values


def _cycle(start: str, parent_of: dict[str, str], joints: dict[str, UrdfJoint]) -> list[str]:
    """The joints of the cycle met by walking up from ``start`` (each link has one parent)."""
    seen: list[str] = []
    link = start
    while link not in seen:
        seen.append(link)
        link = joints[parent_of[link]].parent
    loop = seen[seen.index(link) :]
    return [parent_of[name] for name in reversed(loop)]
