"""Acceptance test of issue 8: the CLI's ``main`` fuzzed in-process over the policy grammar.

Random policies are drawn from the whitelist grammar (variables ``t, z0, zd0, theta0, thetad0``,
named parameters, the functions ``sin cos tan asin acos atan sqrt exp log``, ``pi``, ``E``,
numbers, ``+ - * / ** ^``, signs and parentheses) mixed with every hostile class the new-user
trial found (singular at t = 0, infinite constants, deep nesting and long chains, exponent
towers, complex constants, look-alike letters, control characters, over-long text, malformed
``--param`` items and model constants out of range) and random garbage.  For every example
``main`` must return 0 or 2 -- no exception may escape it (argparse's ``SystemExit(2)`` is its
documented exit) -- a refusal must be one line on stderr, a success must print parseable JSON,
no example may take longer than :data:`PER_EXAMPLE_SECONDS` (a SIGALRM turns a hang into a
failure naming the argv) nor grow the process by more than :data:`MEMORY_HEADROOM` (an address-space
limit turns a memory explosion into a ``MemoryError``, so the test fails instead of the machine).

Budget: ``derive det`` (symbolic, fast) carries the bulk (:data:`DERIVE_EXAMPLES`); the numeric
commands ``orbit`` (one stride) and ``fixed-point`` run at ``--dps 15`` on fewer examples
(:data:`NUMERIC_EXAMPLES`), most of them hostile so they are refused before any integration.
The parser of ``main`` is built once (``build_parser`` memoised for the test only); everything
after argument parsing is the real command.
"""

import contextlib
import functools
import io
import json
import re
import resource
import signal
import time
import traceback

import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from symfactor.proofs import cli

DERIVE_EXAMPLES = 700
HOSTILE_EXAMPLES = 1300
NUMERIC_EXAMPLES = 60
PER_EXAMPLE_SECONDS = 20
#: ``derive`` answers a valid policy too heavy for SymPy with its own one-line TimeLimitExceeded (exit 2):
#: its limit is set below the watchdog, so the contract under test is the tool's (its default is 60 s;
#: a run found ``sin(1)**117 * 1/t`` taking 1-6 s alone and over 20 s once late in a long fuzz process).
DERIVE_LIMIT = ("--time-limit", str(PER_EXAMPLE_SECONDS - 5))
MEMORY_HEADROOM = 3 * 2**30  # bytes of address space an example may add

FUNCS = ["sin", "cos", "tan", "asin", "acos", "atan", "sqrt", "exp", "log"]
VARIABLES = ["t", "z0", "zd0", "theta0", "thetad0"]
PARAMS = {"omega": "14", "k": "1/6", "alpha_A": "4", "beta": "1.07"}
OPS = ["+", "-", "*", "/", "**", "^"]
NUMBERS = ["0", "1", "2", "3.3", "0.5", "1e-5", "1e-301", "1e300", "10**300", "9**64", "2**64", "1e308", "7",
           "123456789", "0.0", "00", "1_000"]
HOSTILE = [
    "1/t", "log(t)", "log(0)", "0**-1", "0^-1", "tan(pi/2)", "zoo", "nan", "oo", "I", "sqrt(-1)", "acos(2)",
    "((((9**64)**64)**64)**64)", "exp(exp(exp(10)))", "(t**64)**64", "t**(9**64)", "2**(100*sqrt(-1))",
    "sin(1000*sqrt(-1))", "(-8)**(1/3)", "1/(1-1)", "log(1-1)", "0/0", "\u043emega", "t\x00", "t\u200b",
    "\uff54", "__import__('os')", "t.real", "lambda: 1", "[t]", "t if t else 1", "'t'", "t @ t", "t // 2",
    "t % 2", "sin(t, t)", "sin(x=t)", "E0", "sqrt(1 - E0)", "1j", "True", "None", "...", "t;t", "t\nt", "",
]


def _parenthesize(text: str, wrap: bool) -> str:
    return f"({text})" if wrap else text


@st.composite
def _binary(draw, children):
    left, right = draw(children), draw(children)
    op = draw(st.sampled_from(OPS))
    return _parenthesize(f"{left}{op}{right}", draw(st.booleans()))


LEAVES = st.one_of(st.sampled_from(VARIABLES[:3] * 3 + VARIABLES[3:] + list(PARAMS) + ["pi", "E"]),
                   st.sampled_from(NUMBERS), st.integers(0, 10**6).map(str),
                   st.floats(0, 1e6, allow_nan=False, allow_infinity=False).map(repr))
GRAMMAR = st.recursive(
    LEAVES,
    lambda children: st.one_of(
        _binary(children),
        st.tuples(st.sampled_from(FUNCS), children).map(lambda fc: f"{fc[0]}({fc[1]})"),
        st.tuples(st.sampled_from(["-", "+", "--"]), children).map(lambda sc: sc[0] + sc[1]),
    ),
    max_leaves=5,
)
CHAINS = st.one_of(
    st.integers(1, 1200).map(lambda n: "+".join(["t"] * n)),
    st.integers(1, 2100).map(lambda n: "-" * n + "t"),
    st.integers(1, 700).map(lambda n: "**".join(["t"] * n)),
    st.integers(1, 120).map(lambda n: "sin(" * n + "t" + ")" * n),
    st.integers(1, 250).map(lambda n: "(" * n + "t" + ")" * n),
    st.integers(1, 60).map(lambda n: "t*(1+" * n + "t" + ")" * n),
)
GARBAGE = st.text(alphabet="tz0d+-*/^()., sincoqrtexplgaE\u03c0\u043e\x00\t\n'\"[]{}_=<>!", max_size=40)


KINDS = ["grammar", "hostile", "mixed", "chain", "garbage", "inserted"]


@st.composite
def _policy(draw, weights=(6, 1, 2, 1, 1, 1)):
    kind = draw(st.sampled_from([k for k, w in zip(KINDS, weights) for _ in range(w)]))
    if kind == "grammar":
        return draw(GRAMMAR)
    if kind == "hostile":
        return draw(st.sampled_from(HOSTILE))
    if kind == "mixed":
        return f"{draw(GRAMMAR)} {draw(st.sampled_from(['+', '*', '-', '/']))} {draw(st.sampled_from(HOSTILE))}"
    if kind == "chain":
        return draw(CHAINS)
    if kind == "garbage":
        return draw(GARBAGE)
    text = draw(GRAMMAR)
    pos = draw(st.integers(0, len(text)))
    return text[:pos] + draw(st.sampled_from(["\u043e", "\u0430", "\x00", "\u200b", "\xa0", "\u2212"])) + text[pos:]


BAD_PARAM_ITEMS = ["k", "k=", "=1", "k=log(0)", "\u043emega=1", "k=1e999", "k=t", "k=sqrt(-1)", "k==1", "sin=1",
                   "E0=3", "gamma=1", "k=((((9**64)**64)**64)**64)", "_k=1", "k=1/0", "omega=1"]
MODEL_OPTIONS = [[], [], [], [], ["--E0", "1e300"], ["--E0", "-1"], ["--E0", "abc"], ["--gamma", "1e5"],
                 ["--gamma", "((((9**64)**64)**64)**64)"], ["--E0", "2.5"], ["--gamma", "20"],
                 ["--model", "slip3d"], ["--model", "slip3d", "--I", "1e-3"], ["--model", "slip3d", "--I", "0.489"],
                 ["--I", "1"], ["--E0", "pi"], ["--potential", "g*(zeta-1)**2/2"]]


@st.composite
def _options(draw, policy: str, hostile: bool = False, friendly: bool = False):
    """``--policy``, ``--param`` and model options; ``hostile`` adds more bad items, ``friendly`` fewer."""
    used = set(re.findall(r"[A-Za-z_][A-Za-z_0-9]*", policy)) & set(PARAMS)
    argv = [f"--policy={policy}"]
    for name in sorted(used):
        if friendly or draw(st.integers(0, 9)):  # usually give every parameter the policy names
            argv += ["--param", f"{name}={PARAMS[name]}"]
    if not draw(st.integers(0, 1 if hostile else 19 if friendly else 5)):
        argv += ["--param", draw(st.sampled_from(BAD_PARAM_ITEMS))]
    model = draw(st.sampled_from(MODEL_OPTIONS[:4] * 4 + MODEL_OPTIONS if friendly else MODEL_OPTIONS))
    if "--potential" in model:
        argv += ["--param", "g=10"]
    if draw(st.integers(0, 7)) == 0:
        argv += ["--active-after", "apex"]
    return argv + model


class _Output:
    def __init__(self, out: str, err: str):
        self.out, self.err = out, err


class _Hang(BaseException):
    """Raised by SIGALRM; a BaseException so no ``except Exception`` in the code under test eats it."""


@pytest.fixture
def run_main(monkeypatch):
    monkeypatch.setattr(cli, "build_parser", functools.lru_cache(maxsize=1)(cli.build_parser))
    stats = {"examples": 0, "exit 0": 0, "exit 2": 0, "seconds": 0.0}

    def _alarm(signum, frame):
        raise _Hang()

    previous = signal.signal(signal.SIGALRM, _alarm)
    # a memory explosion must fail this test (MemoryError escapes main), not the machine
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    with open("/proc/self/status") as fh:
        vm = next(int(line.split()[1]) * 1024 for line in fh if line.startswith("VmSize:"))
    limit = vm + MEMORY_HEADROOM
    if hard == resource.RLIM_INFINITY or limit < hard:
        resource.setrlimit(resource.RLIMIT_AS, (limit, hard))

    def run(argv):
        start = time.monotonic()
        stdout, stderr = io.StringIO(), io.StringIO()
        signal.alarm(PER_EXAMPLE_SECONDS)
        try:
            with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
                code = cli.main(argv)
        except SystemExit as exc:  # argparse: usage errors exit 2 with one line
            code = exc.code
        except _Hang:
            pytest.fail(f"no answer within {PER_EXAMPLE_SECONDS} s: {argv!r}")
        except BaseException as exc:  # noqa: BLE001 - the point: nothing but SystemExit may escape main
            where = traceback.format_exc(limit=-4)
            pytest.fail(f"{type(exc).__name__} escaped main for {argv!r}: {exc}\n{where}")
        finally:
            signal.alarm(0)
        out = _Output(stdout.getvalue(), stderr.getvalue())
        stats["examples"] += 1
        stats["seconds"] += time.monotonic() - start
        assert code in (0, 2), (code, argv, out.err[-500:])
        stats[f"exit {code}"] += 1
        if code == 2:
            line = out.err.strip()
            assert line.startswith("symfactor") and "\n" not in line and "Traceback" not in line, (argv, out.err)
        elif "--json" in argv:
            json.loads(out.out)
        return code

    yield run, stats
    signal.signal(signal.SIGALRM, previous)
    resource.setrlimit(resource.RLIMIT_AS, (soft, hard))
    print(f"\nfuzz: {stats}")


def _fuzz_settings(examples: int):
    """Hypothesis settings of a fuzz test: ``examples`` runs, no deadline or database, slow draws allowed."""
    return settings(max_examples=examples, deadline=None, database=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.filter_too_much,
                                           HealthCheck.function_scoped_fixture])


@_fuzz_settings(DERIVE_EXAMPLES)
@given(data=st.data())
def test_fuzz_derive_det(run_main, data):
    run, stats = run_main
    policy = data.draw(_policy(), label="policy")
    run(["derive", "det", *data.draw(_options(policy), label="options"), "--json", *DERIVE_LIMIT])


@_fuzz_settings(HOSTILE_EXAMPLES)
@given(data=st.data())
def test_fuzz_derive_det_hostile(run_main, data):
    """The hostile classes weighted up (each refused early, so many more examples fit the budget)."""
    run, stats = run_main
    policy = data.draw(_policy(weights=(1, 3, 3, 2, 2, 2)), label="policy")
    run(["derive", "det", *data.draw(_options(policy, hostile=True), label="options"), "--json", *DERIVE_LIMIT])


NUMERIC_POLICY = st.one_of(
    st.sampled_from([f"omega*t + k*acos(z0) + alpha_A + {h}" for h in HOSTILE[:24]]),
    _policy(),
    # usable policies near the paper's (49), so that integrations run too
    GRAMMAR.map(lambda g: f"omega*t + k*acos(z0) + alpha_A + ({g})/1000"),
)


@_fuzz_settings(NUMERIC_EXAMPLES)
@given(data=st.data())
def test_fuzz_numeric(run_main, data):
    run, stats = run_main
    policy = data.draw(NUMERIC_POLICY, label="policy")
    options = data.draw(_options(policy, friendly=True), label="options")
    if data.draw(st.booleans(), label="orbit"):
        n = 4 if "slip3d" in options else 2
        x0 = "0.9,0,0.1,0" if n == 4 else "0.9,0.1"
        run(["orbit", *options, "--x0", x0, "--strides", "1", "--dps", "15", "--json"])
    else:
        run(["fixed-point", *options, "--dps", "15", "--json"])


def test_fuzz_counts_are_what_the_acceptance_asks():
    assert DERIVE_EXAMPLES + HOSTILE_EXAMPLES + NUMERIC_EXAMPLES >= 2000
