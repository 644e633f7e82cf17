"""The provenance record: what a result needs to be told apart and made again."""

import json
import subprocess
from pathlib import Path

import forceimpedance as fi
from forceimpedance.laws.adaptation import StiffnessAdaptation
from forceimpedance.studies import provenance as prov_mod
from forceimpedance.studies.provenance import provenance, source_revision
from forceimpedance.studies.scenario import load

ROOT = Path(__file__).resolve().parents[1]


def test_record_names_the_source_revision_and_the_unrecorded_defaults():
    """A scenario records only what it sets; the record adds the adaptive controller's
    defaults (a later version may change them) and the source commit (the version number
    is the same for every commit of a release)."""
    rec = provenance([load("case1")], argv=["fic", "run", "case1"])
    json.dumps(rec)  # JSON-ready
    assert rec["forceimpedance"] == fi.__version__
    assert rec["defaults"]["adaptation"]["tau_est"] == StiffnessAdaptation().tau_est
    assert rec["defaults"]["adaptation"]["bandwidth"] == StiffnessAdaptation().bandwidth
    git = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True,
                         text=True, check=False)  # fmt: skip
    if git.returncode == 0:  # a checkout: the record's commit is the checkout's
        assert rec["source"]["commit"] == git.stdout.strip()
        assert isinstance(rec["source"]["modified"], bool)
    else:
        assert rec["source"] == {"commit": None, "modified": None}


def test_outside_a_checkout_the_revision_is_unknown(monkeypatch):
    monkeypatch.setattr(prov_mod, "_git", lambda *args: None)
    assert source_revision() == {"commit": None, "modified": None}
