"""The fallback policy: for each method, what runs in order and when it gives way.

A method that cannot deliver a bijective map in float64 (a convex-combination
map that packs a long thin protrusion below what float64 resolves, a
cotangent map that folds) gives way to the next step of its row of
:data:`POLICY`; the last step's map is returned whatever it is, with its
flipped and collapsed faces counted.  Every step that ran is recorded in the
result's ``attempts`` and explained in its ``reason``; a fallback outside
``auto`` is also a warning.  The methods themselves know nothing of each
other: their public functions, called with ``fallback=True``, ask :func:`run`.
"""

from __future__ import annotations

import inspect
import time
from dataclasses import dataclass, field

from ..mesh import errors
from .registry import AUTO, get_method
from .result import Attempt

__all__ = ["CONDITIONS", "CRUSHED", "POLICY", "Step", "refinement_start", "run",
           "steps_of"]


@dataclass(frozen=True)
class Step:
    """One step of a method's row of :data:`POLICY`.

    Attributes
    ----------
    method : str
        The method that runs (a name of :data:`spherical.maps.registry.METHODS`).
    label : str
        How the reason and the warnings call it.
    options : dict
        Options this step always gets.
    user_options : bool
        Whether the caller's options (``parameterize(..., **options)``) apply
        to this step (they do to the first step of a method's own row).
    only_if : str or None
        A name of :data:`CONDITIONS`: the step runs only when it holds for the
        previous attempt's map; otherwise it is skipped.
    gives_way_on : tuple of str
        Exception classes (names in :mod:`spherical.mesh.errors`) that make
        the step give way instead of stopping the run (the last step's
        exceptions always propagate).
    not_applicable : str
        What the reason says when the step raised one of those.
    kept : str
        What the reason says when its map is kept (a format string of ``r``,
        the map, and ``label``).
    """

    method: str
    label: str
    options: dict = field(default_factory=dict)
    user_options: bool = False
    only_if: str | None = None
    gives_way_on: tuple = ("MethodError",)
    not_applicable: str = "{label} failed"
    kept: str = "{label} is bijective"


def _few_collapsed(prev, check):
    """No flipped face, and at most 5% of the faces collapsed."""
    return (prev is not None and prev.flipped == 0
            and prev.collapsed <= 0.05 * len(check.F))


#: Conditions a step can require of the previous attempt's map.
CONDITIONS = {"few_collapsed": _few_collapsed}

_PROGRESSIVE = Step("progressive", "the coarse-to-fine progressive map",
                    kept="{label} is bijective by construction")

#: For each method name, the steps that run in order.
POLICY = {
    AUTO: (
        # a radial projection when the kernel has a safe margin; the cheap
        # refutation (decide) stops at the first sample of planes that
        # already shows the kernel is empty
        Step("kernel", "the kernel map", {"decide": True},
             gives_way_on=("NotStarShaped", "MethodError"),
             not_applicable="not star-shaped or no kernel found",
             kept="star-shaped: kernel inradius "
                  "{r.details.relative_inradius:.3g} of the bounding-box diagonal"),
        # positive and symmetric weights: an embedding by Tutte's theorem,
        # one sparse Cholesky factorisation, harmonic where the cotangent
        # weights are positive (so nearly conformal)
        Step("tutte", "the clamped cotangent Tutte map",
             {"weights": "clamped_cotangent", "reweight": 0, "refine": 1,
              "lazy_refine": True, "retry": False}),
        # a few collapsed faces: area-stretch reweighting usually spreads
        # them out in a few solves
        Step("tutte", "its area-stretch reweighting",
             {"weights": "clamped_cotangent", "reweight": 8, "retry": False},
             only_if="few_collapsed"),
        # two discs keep many thin limbs apart where one triangle crowds them
        Step("hemispheres", "the two-hemisphere map"),
        _PROGRESSIVE,
    ),
    "kernel": (Step("kernel", "the kernel map", user_options=True,
                    gives_way_on=()),),
    "tutte": (Step("tutte", "the Tutte map", user_options=True),
              _PROGRESSIVE),
    "hemispheres": (Step("hemispheres", "the two-hemisphere map",
                         user_options=True),
                    _PROGRESSIVE),
    "conformal": (Step("conformal", "the conformal (cotangent) map",
                       user_options=True),
                  Step("tutte", "the convex-weight Tutte map"),
                  _PROGRESSIVE),
    "progressive": (Step("progressive", "the coarse-to-fine progressive map",
                         user_options=True, gives_way_on=()),),
    "balanced": (Step("balanced", "the balanced map", user_options=True,
                      kept="{label} is bijective by construction"),
                 _PROGRESSIVE),
    "relax": (Step("relax", "the relaxed map", user_options=True, gives_way_on=(),
                   kept="{label} (no guarantee; flips are counted)"),),
}


def steps_of(method):
    """The steps of ``method``'s row of :data:`POLICY` (ValueError if unknown)."""
    if method != AUTO:
        get_method(method)  # an unknown name: the error lists the known ones
    try:
        return POLICY[method]
    except KeyError:
        raise ValueError(f"method {method!r} has no fallback policy") from None


_SIGNATURES = {}


def _accepts(fn, name):
    params = _SIGNATURES.get(fn)
    if params is None:
        params = _SIGNATURES[fn] = set(inspect.signature(fn).parameters)
    return name in params


def run(method, check, options=None, *, progress=False, started=None):
    """Run ``method``'s row of :data:`POLICY` on a validated mesh.

    Parameters
    ----------
    method : str
        ``"auto"`` or a method name.
    check : MeshCheck
        The validated mesh.
    options : dict, optional
        The caller's options, for the steps that take them.
    progress : bool, default: False
        Passed to the methods that show progress.
    started : float, optional
        ``time.perf_counter()`` at the start of the whole call (validation
        included), for the result's ``seconds``.

    Returns
    -------
    SphericalMap
        The first bijective map, or the last step's map; ``method`` names the
        method that made it, ``requested_method`` is ``method`` asked for,
        ``attempts`` lists every step, ``reason`` says why.

    Raises
    ------
    MeshError, MethodError
        As the last step that ran raised them.
    """
    t0 = time.perf_counter() if started is None else started
    steps = steps_of(method)
    options = dict(options or {})
    attempts, phrases, notes = [], [], []
    prev = problem = None
    for i, step in enumerate(steps):
        last = i == len(steps) - 1
        if step.only_if is not None and not CONDITIONS[step.only_if](prev, check):
            attempts.append(Attempt(step.method, step.label, "skipped",
                                    reason=CONDITIONS[step.only_if].__doc__.strip()))
            continue
        fn = get_method(step.method).load()
        opts = {**step.options, **(options if step.user_options else {})}
        if _accepts(fn, "retry"):
            # a method retries with its other weights before it gives way, as
            # its own function does with fallback=True: fallback=False below
            # would turn the retry off (a step or the user may still say no)
            opts.setdefault("retry", True)
        call = dict(opts)
        if _accepts(fn, "fallback"):
            call["fallback"] = False
        if _accepts(fn, "progress"):
            call["progress"] = progress
        t1 = time.perf_counter()
        catch = tuple(getattr(errors, n) for n in step.gives_way_on)
        try:
            r = fn(check, **call)
        except catch as exc:
            if last:
                raise
            why = step.not_applicable.format(label=step.label)
            attempts.append(Attempt(step.method, step.label, "failed",
                                    reason=f"{why}: {exc}",
                                    seconds=time.perf_counter() - t1, options=opts))
            phrases.append(f"{why} ({exc})")
            problem = f"{why} ({exc})"
            continue
        a = Attempt(step.method, step.label, "kept", flipped=r.flipped,
                    collapsed=r.collapsed, seconds=time.perf_counter() - t1,
                    options=opts)
        attempts.append(a)
        if r.bijective or last:
            a.reason = (step.kept.format(r=r, label=step.label) if r.bijective
                        else f"{step.label} was used, not bijective")
            phrases.append(a.reason)
            if problem is not None and method != AUTO:
                notes.append(
                    f"{problem}; fell back to {step.label}, which has "
                    f"{r.flipped} flipped and {r.collapsed} collapsed faces")
            break
        a.outcome = "gave way"
        a.reason = (f"{step.label} had {r.flipped} flipped and {r.collapsed} "
                    "collapsed faces")
        phrases.append(a.reason)
        prev, problem = r, a.reason
    r.requested_method = method
    r.attempts = attempts
    r.reason = "; ".join(phrases)
    r.options = options
    r.warnings = r.warnings + [w for w in notes if w not in r.warnings]
    r.seconds = time.perf_counter() - t0
    return r


#: A map whose largest area ratio (either way) is beyond this has parts
#: crushed by orders of magnitude (the limbs of a conformal map): the
#: refinements of :func:`spherical.maps.parameterize.parameterize` then start
#: from the balanced map instead, since a flow from there stalls far from its
#: goal (the area refinement of a dumbbell's Tutte map: mean |log area ratio|
#: 11.6 -> 9.2; from the balanced map 0.74 -> 0.04).
CRUSHED = 1e3


def refinement_start(result, check, refine, *, progress=False):
    """The map a refinement starts from: ``result``, or the balanced map when
    ``result``'s areas are crushed (largest area ratio beyond
    :data:`CRUSHED`).

    Parameters
    ----------
    result : SphericalMap
        The method's map (what :func:`run` returned).
    check : MeshCheck
        The validated mesh.
    refine : str
        The refinement asked for, for the reason.
    progress : bool, default: False

    Returns
    -------
    SphericalMap
        ``result`` itself, or the balanced map with ``result``'s attempts
        before its own, ``requested_method`` kept, and the reason (and, when
        the method was named, a warning) saying why.
    """
    if result.method == "balanced" or not result.bijective:
        return result
    worst = result.report()["distortion"]["max_area_ratio"]
    if worst is None or not worst > CRUSHED:
        return result
    start = run("balanced", check, progress=progress)
    why = (f"the {refine} refinement starts from the balanced map: the "
           f"{result.method} map's largest area ratio is {worst:.3g} (> {CRUSHED:g}), "
           "and a refinement of crushed parts stalls")
    start.requested_method = result.requested_method
    start.attempts = list(result.attempts) + list(start.attempts)
    start.reason = f"{result.reason}; {why}"
    start.options = result.options
    if result.requested_method != AUTO:
        start.warnings = [*result.warnings, why]
    else:
        start.warnings = list(result.warnings)
    return start
