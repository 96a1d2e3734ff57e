"""User model files: a declarative TOML file (parsed, never evaluated) or a Python file (the
user's own code, imported as such).

TOML layout (every expression goes through the whitelist parser
:func:`symfactor.symbolic.expressions.parse_expression`; unknown keys, dunder or non-identifier
names and unknown functions are refused with :class:`ModelFileError` naming the field)::

    name = "my-slip"
    doc = "..."
    [parameters.gamma]            # default (exact), optional lo, hi, unit, doc, positive
    default = "13"
    [[phases]]                    # either state + field, or positions + velocities + energy;
    name = "stance"               # optional flow = [...]: closed form x(t; x0), verified;
                                  # optional domain = ["z"]: kept positive along the phase
    positions = ["y", "z"]
    velocities = ["yd", "zd"]
    energy = "(yd^2 + zd^2)/2 + z + gamma/2*(sqrt(y^2 + z^2) - 1)^2"
    [[cycle]]                     # phase, guard, direction (+1/-1), optional reset, target, t_max,
                                  # policy (a policy variable phi(t, x0) the guard uses)
    phase = "stance"
    guard = "y^2 + z^2 - 1"
    direction = 1
    [[sections]]                  # name, coordinates, sigma, pi, optional post, box, symmetry,
    ...                           # symmetry_reversor
    [[reversors]]                 # name, phase, map, kind ("reversal" | "equivariance")

A phase given by its energy ``E = T(q, qd) + V(q)`` gets its field from the Lagrangian
``L = T - V`` (``V = E`` at ``qd = 0``) by the Euler-Lagrange equations.  A phase's ``flow``
lists the closed-form solution in the elapsed time ``t`` and the state names (standing for the
phase's initial state), e.g. ``flow = ["y + yd*t", "z + zd*t - t^2/2", "yd", "zd - t"]``; it is
verified against the field when the model is built.
"""

from __future__ import annotations

import importlib.util
import sys
import tomllib
from dataclasses import replace
from pathlib import Path

import sympy as sp

from ..errors import InvalidExpression, InvalidModel, SymfactorError
from ..expressions import CONSTANTS, FUNCTIONS, parse_expression
from .hybrid import FLOW_TIME, Guard, HybridModel, Parameter, Phase, Reversor, Section, Transition, real_symbols

__all__ = ["ModelFileError", "load_model_file", "model_from_toml"]


class ModelFileError(InvalidModel):
    """A model file is malformed; names the file and the field."""

    def __init__(self, path, field: str, detail: str):
        self.path = str(path)
        self.field = field
        self.detail = detail
        self.condition = field
        Exception.__init__(self, f"model file {self.path}: field {field!r}: {detail}")


#: Largest Lagrangian phase (positions): the symbolic Euler-Lagrange solve of a dense trigonometric
#: mass matrix grows factorially (4 positions ~1 s, 5 ~16 s, 8 > 60 s).
MAX_POSITIONS = 4
#: Largest phase given by its field (state variables).
MAX_STATE = 12

_TOP = {"name", "doc", "parameters", "phases", "cycle", "sections", "reversors"}
_PARAM = {"default", "lo", "hi", "unit", "doc", "positive"}
_PHASE = {"name", "state", "field", "positions", "velocities", "energy", "invariants", "flow", "domain"}
_CYCLE = {"phase", "guard", "guard_name", "direction", "reset", "target", "t_max", "policy"}
_SECTION = {"name", "coordinates", "sigma", "pi", "post", "box", "symmetry", "symmetry_reversor", "doc"}
_REVERSOR = {"name", "phase", "map", "kind", "doc"}


def _keys(path, where, table, allowed):
    if not isinstance(table, dict):
        raise ModelFileError(path, where, f"a table expected, got {type(table).__name__}")
    extra = set(table) - allowed
    if extra:
        raise ModelFileError(path, f"{where}.{sorted(extra)[0]}", f"unknown key; allowed: {sorted(allowed)}")


def _name(path, where, value):
    if not isinstance(value, str) or not value.isidentifier() or value.startswith("_"):
        raise ModelFileError(path, where, f"received {value!r}, expected a plain identifier (no leading underscore)")
    if value in FUNCTIONS or value in CONSTANTS:
        raise ModelFileError(path, where, f"received {value!r}, a function or constant of the expression grammar; "
                                          "expected another name")
    return value


def _bool(path, where, value):
    if not isinstance(value, bool):
        raise ModelFileError(path, where, f"received {value!r}, expected a TOML boolean (true or false)")
    return value


def _text(path, where, value):
    if not isinstance(value, str):
        raise ModelFileError(path, where, f"received {value!r}, expected a string")
    return value


def _expr(path, where, text, names):
    if isinstance(text, bool):
        raise ModelFileError(path, where, f"received {text!r}, expected an expression")
    if isinstance(text, (int, float)):
        text = repr(text)
    text = _text(path, where, text)
    try:
        return parse_expression(text, names, what=where)
    except InvalidExpression as exc:
        raise ModelFileError(path, where, exc.reason) from None


def _list(path, where, value, n=None):
    if not isinstance(value, list):
        raise ModelFileError(path, where, f"received {value!r}, expected a list")
    if n is not None and len(value) != n:
        raise ModelFileError(path, where, f"{len(value)} entries, expected {n}")
    return value


def _with_flow(path, where, phase: Phase, spec, pnames) -> Phase:
    """``phase`` with the closed-form ``flow`` of its table (parsed, then verified by :class:`Phase`)."""
    if "t" in {str(s) for s in phase.state}:
        raise ModelFileError(path, f"{where}.flow", "a state variable is named 't', the flow's time; rename it")
    names = dict(pnames, t=FLOW_TIME, **{str(s): s for s in phase.state})
    flow = tuple(_expr(path, f"{where}.flow[{j}]", e, names)
                 for j, e in enumerate(_list(path, f"{where}.flow", spec, len(phase.state))))
    try:
        return replace(phase, flow=flow)
    except InvalidModel as exc:
        raise ModelFileError(path, f"{where}.flow", f"phase {phase.name!r}: {exc.detail}") from None


def model_from_toml(text: str, path="<toml>") -> HybridModel:
    """Build a :class:`HybridModel` from TOML text (see the module docstring)."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ModelFileError(path, "toml", str(exc).splitlines()[0]) from None
    _keys(path, "model", data, _TOP)
    name = _text(path, "name", data.get("name", Path(str(path)).stem))
    params = []
    pnames: dict = {}
    for pname, spec in (data.get("parameters") or {}).items():
        _name(path, f"parameters.{pname}", pname)
        _keys(path, f"parameters.{pname}", spec, _PARAM)
        if "default" not in spec:
            raise ModelFileError(path, f"parameters.{pname}.default", "missing")
        vals = {}
        for key in ("default", "lo", "hi"):
            if key in spec:
                e = _expr(path, f"parameters.{pname}.{key}", spec[key], {})
                if not (e.is_number and e.is_real):
                    raise ModelFileError(path, f"parameters.{pname}.{key}", f"a real constant expected, got {e}")
                vals[key] = e
        try:
            params.append(Parameter(pname, vals["default"], vals.get("lo"), vals.get("hi"),
                                    _text(path, f"parameters.{pname}.unit", spec.get("unit", "")),
                                    _text(path, f"parameters.{pname}.doc", spec.get("doc", "")),
                                    _bool(path, f"parameters.{pname}.positive", spec.get("positive", False))))
        except SymfactorError as exc:
            raise ModelFileError(path, f"parameters.{pname}", str(exc)) from None
        pnames[pname] = sp.Symbol(pname, real=True)
    phases = {}
    for i, spec in enumerate(_list(path, "phases", data.get("phases", []))):
        where = f"phases[{i}]"
        _keys(path, where, spec, _PHASE)
        pn = _name(path, f"{where}.name", spec.get("name", f"phase{i}"))
        inv_specs = spec.get("invariants", {})
        if "energy" in spec:
            for key in ("positions", "velocities"):
                if key not in spec:
                    raise ModelFileError(path, f"{where}.{key}", "required with 'energy'")
            q = real_symbols([_name(path, f"{where}.positions", s) for s in _list(path, f"{where}.positions", spec["positions"])])
            if len(q) > MAX_POSITIONS:
                raise ModelFileError(path, f"{where}.positions", f"{len(q)} positions, expected at most {MAX_POSITIONS} "
                                     "for a phase given by its energy (give a larger phase as 'state' and 'field')")
            qd = real_symbols([_name(path, f"{where}.velocities", s)
                               for s in _list(path, f"{where}.velocities", spec["velocities"], len(q))])
            names = dict(pnames, **{str(s): s for s in q + qd})
            Eexpr = _expr(path, f"{where}.energy", spec["energy"], names)
            V = Eexpr.subs({s: 0 for s in qd})
            L = (Eexpr - V) - V
            invs = {k: _expr(path, f"{where}.invariants.{k}", v, names) for k, v in inv_specs.items()}
            try:
                phases[pn] = Phase.from_lagrangian(pn, L, q, qd, invariants=invs)
            except InvalidModel as exc:
                raise ModelFileError(path, f"{where}.energy", f"phase {pn!r}: {exc.detail}") from None
            if "flow" in spec:
                phases[pn] = _with_flow(path, where, phases[pn], spec["flow"], pnames)
        else:
            if "state" not in spec or "field" not in spec:
                raise ModelFileError(path, where, "give 'state' and 'field', or 'positions', 'velocities' and 'energy'")
            X = real_symbols([_name(path, f"{where}.state", s) for s in _list(path, f"{where}.state", spec["state"])])
            if len(X) > MAX_STATE:
                raise ModelFileError(path, f"{where}.state", f"{len(X)} state variables, expected at most {MAX_STATE}")
            names = dict(pnames, **{str(s): s for s in X})
            f = [_expr(path, f"{where}.field[{j}]", e, names)
                 for j, e in enumerate(_list(path, f"{where}.field", spec["field"], len(X)))]
            invs = {k: _expr(path, f"{where}.invariants.{k}", v, names) for k, v in inv_specs.items()}
            phases[pn] = Phase(pn, X, tuple(f), invariants=invs)
            if "flow" in spec:
                phases[pn] = _with_flow(path, where, phases[pn], spec["flow"], pnames)
        if "domain" in spec:
            names = dict(pnames, **{str(s): s for s in phases[pn].state})
            dom = _list(path, f"{where}.domain", spec["domain"])
            exprs = tuple(_expr(path, f"{where}.domain[{j}]", e, names) for j, e in enumerate(dom))
            for j, e in enumerate(exprs):
                if not (e.free_symbols & set(phases[pn].state)):
                    raise ModelFileError(path, f"{where}.domain[{j}]", f"{e} has no state variable; expected an "
                                         f"expression of {[str(v) for v in phases[pn].state]} that stays > 0 in the phase")
            phases[pn] = replace(phases[pn], domain=exprs)
    if not phases:
        raise ModelFileError(path, "phases", "at least one phase")
    cycle = []
    specs = _list(path, "cycle", data.get("cycle", []))
    for i, spec in enumerate(specs):
        where = f"cycle[{i}]"
        _keys(path, where, spec, _CYCLE)
        pn = _text(path, f"{where}.phase", spec.get("phase"))
        if pn not in phases:
            raise ModelFileError(path, f"{where}.phase", f"unknown phase {pn!r}; phases: {sorted(phases)}")
        ph = phases[pn]
        names = dict(pnames, **{str(s): s for s in ph.state})
        policy = None
        if "policy" in spec:
            policy = _name(path, f"{where}.policy", spec["policy"])
            if policy in names or policy == "t":
                raise ModelFileError(path, f"{where}.policy", f"received {policy!r}, already a parameter, a state "
                                                             f"variable of phase {pn!r} or the time 't'; expected a new name")
        gnames = dict(names, **({policy: sp.Symbol(policy, real=True)} if policy else {}))
        g = _expr(path, f"{where}.guard", spec.get("guard"), gnames)
        direction = spec.get("direction", 1)
        if direction not in (1, -1) or isinstance(direction, bool):
            raise ModelFileError(path, f"{where}.direction", f"received {direction!r}, expected 1 or -1")
        reset = None
        target = spec.get("target")
        if target is not None and target not in phases:
            raise ModelFileError(path, f"{where}.target", f"unknown phase {target!r}")
        if "reset" in spec:
            nxt = phases[target] if target else (phases[specs[i + 1]["phase"]] if i + 1 < len(specs) else ph)
            reset = tuple(_expr(path, f"{where}.reset[{j}]", e, names)
                          for j, e in enumerate(_list(path, f"{where}.reset", spec["reset"], len(nxt.state))))
        t_max = _expr(path, f"{where}.t_max", spec.get("t_max", "100"), pnames)
        guard = Guard(_text(path, f"{where}.guard_name", spec.get("guard_name", f"{pn} guard")), g, direction, policy)
        cycle.append(Transition(pn, guard, reset, target, t_max))
    if not cycle:
        raise ModelFileError(path, "cycle", "at least one transition")
    first = phases[cycle[0].phase]
    last = phases[cycle[-1].target] if cycle[-1].target else phases[cycle[-1].phase]
    sections = []
    for i, spec in enumerate(_list(path, "sections", data.get("sections", []))):
        where = f"sections[{i}]"
        _keys(path, where, spec, _SECTION)
        for key in ("coordinates", "sigma", "pi"):
            if key not in spec:
                raise ModelFileError(path, f"{where}.{key}", "missing")
        C = real_symbols([_name(path, f"{where}.coordinates", s) for s in _list(path, f"{where}.coordinates", spec["coordinates"])])
        cn = dict(pnames, **{str(s): s for s in C})
        ln = dict(pnames, **{str(s): s for s in last.state})
        sig = [_expr(path, f"{where}.sigma[{j}]", e, cn)
               for j, e in enumerate(_list(path, f"{where}.sigma", spec["sigma"], len(first.state)))]
        pi = [_expr(path, f"{where}.pi[{j}]", e, ln) for j, e in enumerate(_list(path, f"{where}.pi", spec["pi"], len(C)))]
        post = None
        if "post" in spec:
            post = tuple(_expr(path, f"{where}.post[{j}]", e, cn)
                         for j, e in enumerate(_list(path, f"{where}.post", spec["post"], len(C))))
        box = None
        if "box" in spec:
            box = tuple(tuple(_expr(path, f"{where}.box[{j}]", e, pnames) for e in _list(path, f"{where}.box[{j}]", b, 2))
                        for j, b in enumerate(_list(path, f"{where}.box", spec["box"], len(C))))
        sym = None
        if "symmetry" in spec:
            sn = dict(cn, **{str(s): s for s in first.state})
            sym = tuple(_expr(path, f"{where}.symmetry[{j}]", e, sn) for j, e in enumerate(_list(path, f"{where}.symmetry", spec["symmetry"])))
        sections.append(Section(_text(path, f"{where}.name", spec.get("name", f"section{i}")), C, tuple(sig), tuple(pi),
                                post, _text(path, f"{where}.doc", spec.get("doc", "")), box, sym,
                                spec.get("symmetry_reversor")))
    reversors = []
    for i, spec in enumerate(_list(path, "reversors", data.get("reversors", []))):
        where = f"reversors[{i}]"
        _keys(path, where, spec, _REVERSOR)
        pn = _text(path, f"{where}.phase", spec.get("phase"))
        if pn not in phases:
            raise ModelFileError(path, f"{where}.phase", f"unknown phase {pn!r}")
        names = dict(pnames, **{str(s): s for s in phases[pn].state})
        G = tuple(_expr(path, f"{where}.map[{j}]", e, names)
                  for j, e in enumerate(_list(path, f"{where}.map", spec.get("map"), len(phases[pn].state))))
        kind = spec.get("kind", "reversal")
        if kind not in ("reversal", "equivariance"):
            raise ModelFileError(path, f"{where}.kind", f"received {kind!r}, expected 'reversal' or 'equivariance'")
        reversors.append(Reversor(_text(path, f"{where}.name", spec.get("name", f"G{i}")), pn, G, kind,
                                  doc=_text(path, f"{where}.doc", spec.get("doc", ""))))
    try:
        return HybridModel(name=name, parameters=tuple(params), phases=tuple(phases.values()), cycle=tuple(cycle),
                           sections=tuple(sections), reversors=tuple(reversors), doc=_text(path, "doc", data.get("doc", "")))
    except ModelFileError:
        raise
    except InvalidModel as exc:
        raise ModelFileError(path, exc.condition, exc.detail) from None


def load_model_file(path) -> HybridModel:
    """A model from ``path``: ``.toml`` (declarative, parsed) or ``.py`` (imported: the user's own
    code runs, with the user's rights; it must define ``model`` (a HybridModel) or ``build()``).

    Raises
    ------
    ModelFileError
        Unreadable file, wrong suffix, or a bad field (named in the message).
    """
    p = Path(path)
    if p.suffix not in (".toml", ".py"):
        raise ModelFileError(path, "path", "a .toml (declarative) or .py (Python) model file")
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise ModelFileError(path, "path", f"cannot be read ({exc.strerror or exc})") from None
    except UnicodeDecodeError as exc:
        raise ModelFileError(path, "path", f"not UTF-8 text (byte {exc.start}: {exc.reason})") from None
    if p.suffix == ".toml":
        return model_from_toml(text, path)
    spec = importlib.util.spec_from_file_location(f"symfactor_user_model_{abs(hash(str(p.resolve())))}", p)
    module = importlib.util.module_from_spec(spec)
    try:
        spec.loader.exec_module(module)  # the user's own code, run as an import
    except SymfactorError as exc:
        raise ModelFileError(path, "python", str(exc)) from None
    except Exception as exc:  # noqa: BLE001 - any error in user code becomes one line
        raise ModelFileError(path, "python", f"{type(exc).__name__}: {exc}") from None
    model = getattr(module, "model", None)
    if model is None and callable(getattr(module, "build", None)):
        try:
            model = module.build()
        except SymfactorError as exc:
            raise ModelFileError(path, "build()", str(exc)) from None
        except Exception as exc:  # noqa: BLE001 - any error in user code becomes one line
            raise ModelFileError(path, "build()", f"raised {type(exc).__name__}: {(str(exc).splitlines() or [''])[0]}") from None
    if not isinstance(model, HybridModel):
        raise ModelFileError(path, "model", "the file must define `model` (a HybridModel) or `build()` returning one")
    sys.modules.pop(spec.name, None)
    return model


