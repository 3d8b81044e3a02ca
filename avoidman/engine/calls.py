"""Calls into the compiled kernels: output arrays, serial or threaded drivers (imports numba)."""

from __future__ import annotations

import weakref
from functools import cache

import numpy as np
from numba import get_num_threads

from .kernels import breed as _breed
from .kernels import chain as _chain
from .kernels import first as _first
from .kernels import lanes as _lanes
from .kernels import newton as _newton
from .kernels import planar_decode as _planar_decode
from .kernels import planar_map as _planar_map
from .kernels import potential as _potential
from .kernels import segment_polygon as _segment_polygon
from .pack import packed_chain, packed_scene, unit_ball_volumes
from .workspace import Workspace

#: The analysis kernel's flag of a configuration with a NaN or infinite joint value.
NOT_FINITE = _first.NOT_FINITE

#: Fewest configurations for which the threaded drivers are used (below, one thread is faster).
PARALLEL_MIN = 4 * _chain.CHUNK

#: Names and trailing shapes (from n, m) of the analysis outputs, in kernel argument order.
ANALYSIS_FIELDS = (
    ("tips", lambda n, m: (n + 1, 3), float),
    ("jacobians", lambda n, m: (n, m, n), float),
    ("matrices", lambda n, m: (n, m, n), float),
    ("projector", lambda n, m: (n, n), float),
    ("sigma", lambda n, m: (n, m), float),
    ("axes", lambda n, m: (n, m, m), float),
    ("rank", lambda n, m: (n,), np.int64),
    ("volume", lambda n, m: (n,), float),
    ("ee_sigma", lambda n, m: (m,), float),
    ("tolerance", lambda n, m: (), float),
    ("flags", lambda n, m: (), np.int64),
)


def threads() -> int:
    """Threads the compiled engine's batched drivers use (``numba.get_num_threads``)."""
    return int(get_num_threads())


def _run(rows, parallel, count: int, *arguments) -> None:
    """The threaded driver for large batches, else the rows kernel on this thread."""
    if count >= PARALLEL_MIN and get_num_threads() > 1:
        parallel(*arguments)
    else:
        rows(0, count, *arguments)


def _rows_kernel(one_at_a_time, side_by_side, count: int):
    """The rows kernel for a batch of ``count``: side by side (:mod:`.kernels.lanes`, bit for
    bit the same results) from :data:`~.kernels.lanes.FEWEST` rows on, else one at a time."""
    return side_by_side if count >= _lanes.FEWEST else one_at_a_time


def analysis_outputs(count: int, n: int, m: int) -> dict[str, np.ndarray]:
    """Fresh output arrays of the analysis of ``count`` configurations."""
    return {name: np.empty((count, *shape(n, m)), dtype) for name, shape, dtype in ANALYSIS_FIELDS}


def analyze(robot, configurations: np.ndarray, rtol: float, near_ratio: float, out=None):
    """Tips, Jacobians and the whole first analysis of configurations (B, n), in one pass.

    Args:
        robot: the robot.
        configurations: (B, n) validated, C-contiguous.
        rtol, near_ratio: the rank rule's relative tolerance and the near-singular ratio.
        out: output arrays from :func:`analysis_outputs` of this size to fill (else new ones).

    Returns:
        The dict of output arrays (see :data:`ANALYSIS_FIELDS`).
    """
    chain = packed_chain(robot)
    count, n = configurations.shape
    if out is None:
        out = analysis_outputs(count, n, chain.rows.size)
    _run(
        _rows_kernel(_first.analyze_rows, _lanes.analyze_rows, count),
        _lanes.analyze_parallel,
        count,
        configurations,
        chain.joints,
        chain.parent,
        chain.offset,
        chain.rows,
        float(rtol),
        float(near_ratio),
        chain.coefficients,
        *out.values(),
    )
    return out


#: The float buffer of :func:`~.kernels.first.analyze_one`, in its order: name and shape
#: from (n, m); the chain's arrays, the work arrays of ``analysis_scratch``, the outputs of one
#: configuration (:data:`ANALYSIS_FIELDS`' float ones, with a leading axis of one) and the
#: configuration row.
SINGLE_FLOATS = (
    ("joints", lambda n, m: (n, 16)),
    ("offset", lambda n, m: (n, 3)),
    ("coefficients", lambda n, m: (m + 1,)),
    ("chain_scratch", lambda n, m: (n + 2, 18)),
    ("u", lambda n, m: (m, m)),
    ("work", lambda n, m: (m, n)),
    ("norms", lambda n, m: (m,)),
    ("basis", lambda n, m: (n, n)),
    ("reflectors", lambda n, m: (n, m)),
    ("betas", lambda n, m: (m,)),
)


class SingleBuffers:
    """The two flat buffers of one configuration's analysis (:func:`~.kernels.first.analyze_one`)
    and views of them: the (1, …) outputs by name (as :func:`analysis_outputs` of one) and the
    configuration row (1, n)."""

    def __init__(self, chain) -> None:
        n, m = chain.joints.shape[0], chain.rows.size
        pieces = [(name, shape(n, m)) for name, shape in SINGLE_FLOATS]
        pieces += [
            (name, (1, *shape(n, m))) for name, shape, kind in ANALYSIS_FIELDS if kind is float
        ]
        pieces.append(("q", (1, n)))
        assert len(pieces) == _first.SINGLE_PIECES  # the kernel reads them by position
        sizes = [int(np.prod(shape)) for _, shape in pieces]
        starts = np.concatenate([[0], np.cumsum(sizes)])
        self.floats = np.empty(int(starts[-1]))
        views = {
            name: self.floats[starts[k] : starts[k + 1]].reshape(shape)
            for k, (name, shape) in enumerate(pieces)
        }
        header = [m, *starts]
        self.ints = np.empty(len(header) + 2 * n + m + 1, np.int64)
        self.ints[: len(header)] = header
        rest = len(header)
        self.ints[rest : rest + n] = chain.parent
        self.ints[rest + n : rest + n + m] = chain.rows
        views["rank"] = self.ints[rest + n + m : rest + 2 * n + m].reshape(1, n)
        views["flags"] = self.ints[rest + 2 * n + m :]
        for name in ("joints", "offset", "coefficients"):
            np.copyto(views[name], getattr(chain, name))
        self.outputs = {name: views[name] for name, _, _ in ANALYSIS_FIELDS}
        self.configuration = views["q"]
        self.tolerance_at = int(starts[[name for name, _ in pieces].index("tolerance")])


def single_analysis(robot, template: dict, result_type: type):
    """A call that analyses one configuration of ``robot`` at a time, in buffers reused once
    free: the path of a control loop's ``analyze(robot, q)``, made once per robot by its caller.

    Args:
        robot: the robot.
        template: field name → output name (:data:`ANALYSIS_FIELDS`) of the arrays per
            configuration, and any other keys (with their values) a result starts with.
        result_type: the class of the results; each is made without its ``__init__``, its
            ``__dict__`` the fields.

    Returns:
        ``run(robot, q, rtol, near_ratio) -> (result, flag)``, q (n,) float64 (a non-finite
        entry is flagged, not raised): a result whose fields are the template's keys, views of
        this call's outputs for the output names, ``"q"`` (a copy of ``q``), ``"robot"``,
        ``"rtol"``, ``"tolerance"`` (the rank tolerance) and ``"_buffers"`` (the (1, …) outputs
        by name); and the configuration's flag. A set of buffers comes back only when nothing
        refers to it or to a view of it any more
        (:class:`~avoidman.engine.workspace.Workspace`). An aligned, writeable, contiguous q
        goes straight to the kernel's compiled entry, past numba's dispatch on the argument
        types (the buffers' types are fixed); any other q through the dispatch.
    """
    chain = packed_chain(robot)
    output_names = {key for key, _, _ in ANALYSIS_FIELDS}

    def make():
        buffers = SingleBuffers(chain)
        outputs = buffers.outputs
        fields = {
            name: outputs[value][0] if value in output_names else value
            for name, value in template.items()
        }
        fields["q"] = buffers.configuration[0]
        fields["_buffers"] = outputs
        arrays = [value for value in fields.values() if isinstance(value, np.ndarray)]
        entry = (buffers.floats, buffers.ints, fields, buffers.tolerance_at)
        # a result's fields are a copy of ``fields``; any other view holds a buffer
        return entry, (fields, outputs, *arrays, buffers.floats, buffers.ints)

    take = Workspace(make).take
    dispatch = _first.analyze_one
    floats, ints, _, _ = take()
    entry = _compiled_entry(dispatch, (np.zeros(robot.n), 0.0, 0.0, floats, ints))
    new = object.__new__

    def run(robot, q: np.ndarray, rtol: float, near_ratio: float):
        floats, ints, fields, at = take()
        kernel = entry if q.flags.carray else dispatch
        flag = kernel(q, rtol, near_ratio, floats, ints)
        fields = fields.copy()
        fields["robot"] = robot
        fields["rtol"] = rtol
        fields["tolerance"] = floats[at]
        result = new(result_type)
        result.__dict__ = fields
        return result, flag

    return run


def _compiled_entry(dispatcher, arguments: tuple):
    """The compiled function behind ``dispatcher`` for these arguments' types, called without
    the dispatch on types (numba's entry point); the dispatcher itself where numba keeps none.
    """
    dispatcher(*arguments)  # compiles, or loads from the cache, this specialisation
    signature = tuple(dispatcher.typeof_pyval(value) for value in arguments)
    return getattr(dispatcher.overloads.get(signature), "entry_point", dispatcher)


def kinematics(robot, configurations: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Tips (B, n + 1, 3) and task Jacobians (B, n, m, n) of configurations (B, n)."""
    chain = packed_chain(robot)
    count, n = configurations.shape
    tips = np.empty((count, n + 1, 3))
    jacobians = np.empty((count, n, chain.rows.size, n))
    _run(
        _chain.forward_rows,
        _chain.forward_parallel,
        count,
        configurations,
        chain.joints,
        chain.parent,
        chain.offset,
        chain.rows,
        tips,
        jacobians,
    )
    return tips, jacobians


def amsi(jacobians: np.ndarray, weights, length_unit: float, strict: bool, rtol: float):
    """¹E of Jacobian stacks (..., n, m, n), as ``indices.amsi.amsi_unchecked`` (no target mask)."""
    batch, (m, n) = jacobians.shape[:-3], jacobians.shape[-2:]
    flat = np.ascontiguousarray(jacobians, dtype=float).reshape(-1, n, m, n)
    energy = np.empty(flat.shape[0])
    weights = np.ascontiguousarray(weights, dtype=float)
    factor = 1.0 / length_unit
    arguments = (flat, float(rtol), _coefficients(m), weights, factor, bool(strict), energy)
    count = flat.shape[0]
    rows = _rows_kernel(_first.amsi_rows, _lanes.amsi_rows, count)
    _run(rows, _lanes.amsi_parallel, count, *arguments)
    return energy.reshape(batch)


@cache
def _coefficients(m: int) -> np.ndarray:
    return unit_ball_volumes(m)


def potential(scene, tips: np.ndarray) -> np.ndarray | None:
    """U of arm shapes ``tips`` (..., n + 1, 2 or 3), or ``None`` for a scene with a mesh."""
    packed = packed_scene(scene)
    if packed is None:
        return None
    tips = np.asarray(tips, dtype=float)
    batch = tips.shape[:-2]
    flat = tips.reshape(-1, *tips.shape[-2:])
    if flat.shape[-1] != 3:  # planar shapes: polygons ignore z
        flat = np.concatenate([flat, np.zeros((*flat.shape[:-1], 1))], axis=-1)
    flat = np.ascontiguousarray(flat)
    out = np.empty(flat.shape[0])
    _run(
        _potential.potential_rows,
        _potential.potential_parallel,
        flat.shape[0],
        flat,
        packed.t,
        packed.kinds,
        packed.bounds,
        packed.starts,
        packed.data,
        packed.boundaries,
        packed.table,
        packed.margin,
        out,
    )
    return out.reshape(batch)


def newton_segments(ik, genes: np.ndarray, free_index: np.ndarray):
    """The rigid segments of :meth:`avoidman.optimize.newton_ik.NewtonIK._segments`, compiled.

    Returns:
        ``(rotations, positions, points)``: (B, m, 9) row-major, (B, m, 3) and (B, 3).
    """
    chain = packed_chain(ik.robot)
    count = genes.shape[0]
    rotations = np.empty((count, ik.m, 9))
    positions = np.empty((count, ik.m, 3))
    points = np.empty((count, 3))
    _newton.segments_rows(
        0,
        count,
        np.ascontiguousarray(genes, dtype=float),
        np.ascontiguousarray(free_index, dtype=np.int64),
        chain.joints,
        ik.is_ik,
        ik.ee_parent,
        ik.ee_offset,
        rotations,
        positions,
        points,
    )
    return rotations, positions, points


def newton_start_errors(packed, target: np.ndarray, rows: np.ndarray, ik) -> np.ndarray:
    """Squared EE errors (R, S) of the seeded starts for ``rows`` of packed segments
    (:func:`newton_segments`) and targets (B, m)."""
    rotations, positions, points = packed
    out = np.empty((rows.size, ik.starts.shape[0]))
    _newton.start_errors(
        rotations,
        positions,
        points,
        np.ascontiguousarray(target, dtype=float),
        np.ascontiguousarray(rows, dtype=np.int64),
        ik.starts,
        ik.ik_axes,
        ik.ik_revolute,
        ik.rows_int,
        out,
    )
    return out


def newton_iterate(pieces, point, target, start, ik, packed=None):
    """Levenberg–Marquardt rows of :class:`avoidman.optimize.newton_ik.NewtonIK`, compiled.

    Args:
        pieces: m (rotation (B, 3, 3), position (B, 3)) segments; ``point`` (B, 3) the EE point.
        target: (B, m); start: (B, m) finite starts.
        ik: the :class:`~avoidman.optimize.newton_ik.NewtonIK` (axes, limits, options).
        packed: the same segments as :func:`newton_segments` gives them (then ``pieces`` is
            not read).

    Returns:
        ``(q, e2, iterations)``: (B, m), (B,) squared errors and (B,) iterations per row.
    """
    count, m = start.shape
    if packed is not None:
        rotations, positions, point = packed
    else:
        rotations = np.empty((count, m, 9))
        positions = np.empty((count, m, 3))
        for j, (rotation, position) in enumerate(pieces):
            rotations[:, j] = (
                rotation.reshape(-1, 9) if rotation.shape[0] == count else rotation[0].reshape(9)
            )
            positions[:, j] = position
    q = np.empty((count, m))
    e2 = np.empty(count)
    iterations = np.empty(count, dtype=np.int64)
    _run(
        _newton.iterate_rows,
        _newton.iterate_parallel,
        count,
        rotations,
        positions,
        np.ascontiguousarray(point, dtype=float),
        np.ascontiguousarray(target, dtype=float),
        np.ascontiguousarray(start, dtype=float),
        ik.ik_axes,
        ik.ik_revolute,
        ik.rows_int,
        ik.lower,
        ik.upper,
        ik.wraps,
        ik.tolerance,
        ik.max_iterations,
        ik.max_step,
        ik.bias,
        q,
        e2,
        iterations,
    )
    return q, e2, iterations


#: The packed form of "no scene" for the map kernel (¹E alone).
_NO_SCENE = (
    np.zeros(2),
    np.zeros(0, dtype=np.int64),
    np.zeros((0, 2, 3)),
    np.zeros(1, dtype=np.int64),
    np.zeros(0),
    np.zeros(1),
    np.zeros(2),
    0.0,
)


def planar_map(
    grid, lengths, relative, sign, base, weights, length_unit, strict, rtol, scene, ke, ku
):
    """Cells of a planar distribution map (C, n − 2) on the compiled engine.

    Returns:
        ``(values, energy, potential, ok)``, each (C,): k_e ¹E + k_u U, ¹E, U and reachability
        (the first three are meaningful where ``ok``).
    """
    count = grid.shape[0]
    packed = _NO_SCENE
    if scene is not None:
        p = packed_scene(scene)
        packed = (p.t, p.kinds, p.bounds, p.starts, p.data, p.boundaries, p.table, p.margin)
    values, energy, potential = np.zeros(count), np.zeros(count), np.zeros(count)
    ok = np.zeros(count, dtype=np.bool_)
    _run(
        _planar_map.map_rows,
        _planar_map.map_parallel,
        count,
        np.ascontiguousarray(grid, dtype=float),
        np.ascontiguousarray(lengths, dtype=float),
        np.ascontiguousarray(relative, dtype=float),
        float(sign),
        np.ascontiguousarray(base, dtype=float),
        float(rtol),
        _coefficients(2),
        np.ascontiguousarray(weights, dtype=float),
        1.0 / length_unit,
        bool(strict),
        packed,
        float(ke),
        float(ku),
        values,
        energy,
        potential,
        ok,
    )
    return values, energy, potential, ok


def planar_decode(genes, target, lengths, base, branch):
    """Closed-form decoding of a planar arm's genes (B, n − 2) at targets (2,) or (B, 2).

    Returns:
        ``(q, ok, tips, jacobians)``: (B, n), (B,), (B, n + 1, 3), (B, n, 2, n) for every row
        (the IK joints are meaningful where ``ok``).
    """
    count, n = genes.shape[0], lengths.size
    targets = np.empty((count, 2))  # a copy: a broadcast view would be read-only (2nd compile)
    targets[:] = target
    q = np.empty((count, n))
    ok = np.empty(count, dtype=np.bool_)
    tips = np.empty((count, n + 1, 3))
    jacobians = np.empty((count, n, 2, n))
    _planar_decode.decode_rows(
        0,
        count,
        np.ascontiguousarray(genes, dtype=float),
        targets,
        np.ascontiguousarray(lengths, dtype=float),
        np.ascontiguousarray(base, dtype=float),
        float(branch),
        q,
        ok,
        tips,
        jacobians,
    )
    return q, ok, tips, jacobians


def polygon_separated(vertices, edges, length2, outward, start: np.ndarray, end: np.ndarray):
    """Closest pairs of segments (S, 2) and a polygon's boundary, assuming no crossing, and
    whether each segment meets the polygon: ``(distance, fraction, point, target, normal,
    meet)`` (:func:`avoidman.engine.kernels.segment_polygon.separated_rows`)."""
    a = np.ascontiguousarray(start, dtype=float)
    b = np.ascontiguousarray(end, dtype=float)
    count = a.shape[0]
    distance, fraction = np.empty(count), np.empty(count)
    point, target, normal = np.empty((count, 2)), np.empty((count, 2)), np.empty((count, 2))
    meet = np.empty(count, dtype=np.bool_)
    _segment_polygon.separated_rows(
        vertices, edges, length2, outward, a, b, distance, fraction, point, target, normal, meet
    )
    return distance, fraction, point, target, normal, meet


def breed(genes, q, fitness, elite, entrants, uniform, normal, parametrization, settings):
    """The elite and children rows of the GA's next population and their warm starts
    (:func:`avoidman.engine.kernels.breed.breed_rows`); ``settings``: (crossover name,
    crossover rate, blend α, mutation rate, mutation scale, mutation spread)."""
    name, rate, blend, mutation_rate, mutation_scale, spread = settings
    rows = elite.size + normal.shape[0]
    out_genes = np.empty((rows, genes.shape[1]))
    out_warm = np.empty((rows, q.shape[1]))
    _breed.breed_rows(
        np.ascontiguousarray(genes, dtype=float),
        np.ascontiguousarray(q, dtype=float),
        np.ascontiguousarray(fitness, dtype=float),
        np.ascontiguousarray(elite, dtype=np.int64),
        np.ascontiguousarray(entrants, dtype=np.int64),
        uniform,
        normal,
        *_genes_layout(parametrization),
        _CROSSOVER_CODES[name],
        float(rate),
        float(blend),
        float(mutation_rate),
        float(mutation_scale),
        float(spread),
        out_genes,
        out_warm,
    )
    return out_genes, out_warm


_CROSSOVER_CODES = {"blend": _breed.BLEND, "uniform": _breed.UNIFORM, "none": _breed.NO_CROSSOVER}

_layouts: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _genes_layout(parametrization) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(wraps, lower, upper) of the genes as contiguous arrays (once per parametrization)."""
    layout = _layouts.get(parametrization)
    if layout is None:
        layout = _layouts[parametrization] = (
            np.ascontiguousarray(parametrization.gene_wraps, dtype=np.bool_),
            np.ascontiguousarray(parametrization.gene_lower, dtype=float),
            np.ascontiguousarray(parametrization.gene_upper, dtype=float),
        )
    return layout
