"""``symfactor check --jobs``: the parallel runner gives the report of the sequential one."""

import re

import pytest

from symfactor.proofs import registry
from symfactor.proofs.cli import main


def _claims():
    # cheap claims from three sections (three worker tasks)
    return registry.select("lemma2.toy,lemma1.toy-sheared,lls.thm4.point-liouville,lls.lemma1.factorisation,eq15*")


def _strip_times(d):
    return {k: re.sub(r"\d+\.\d+ s\b", "T s", v) if isinstance(v, str) else v for k, v in d.items()}


def test_parallel_report_equals_sequential():
    claims = _claims()
    assert len({c.section for c in claims}) >= 2
    seen = []
    par = registry.run_claims(30, claims=claims, jobs=2, progress=lambda c, o: seen.append((c.id, o is None)))
    seq = registry.run_claims(30, claims=claims, jobs=1)
    assert [o.claim.id for o in par.outcomes] == [c.id for c in claims]
    assert [_strip_times(o.as_dict()) for o in par.outcomes] == [_strip_times(o.as_dict()) for o in seq.outcomes]
    assert par.exit_status == seq.exit_status == 0
    # every claim reported once started and once finished, the start first
    for c in claims:
        marks = [start for cid, start in seen if cid == c.id]
        assert marks == [True, False]


@pytest.mark.parametrize("bad", ["0", "-3"])
def test_jobs_below_one_is_refused(bad, capsys, tmp_path):
    assert main(["check", "--only", "lemma2.toy", "--jobs", bad, "--out", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--jobs" in err[0] and bad in err[0]


def test_run_claims_refuses_bad_jobs():
    with pytest.raises(ValueError, match="jobs"):
        registry.run_claims(30, claims=_claims()[:1], jobs=0)
