"""The report says only what is true of the run it describes (issue 22, item 2).

One short paper run (12 s, the ``mrac_dr`` scenario and its supplementary variant, figures
drawn inline) is rendered and read back:

- every id the report cites (errata ``E``/``C``, interpretations ``I``, claims ``V-*``/``VI.*``,
  observations ``O.*``, any other id-shaped token) exists in the errata table
  (:mod:`design.errata`) or the claim table;
- the figures it links are exactly the PNG files in the output folder;
- its "What is not reproduced" list is exactly the claims of ``claims.json`` whose verdict is
  not ``'reproduced'``.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from design.errata import ERRATUM_IDS, INTERPRETATION_IDS
from sim.output.report import CLAIMS, OBSERVATIONS, REPRODUCED
from sim.output.report.citations import cited_ids, unknown_citations


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    from design.parameters import load_parameters
    from sim.studies.paper import run_paper, variant_parameters

    out = tmp_path_factory.mktemp("paper")
    # a stale figure of an earlier run that this run does not draw must not be listed
    (out / "mrac_dr").mkdir()
    (out / "mrac_dr" / "fig99_all_tracking.png").write_bytes(b"old")
    params = variant_parameters(load_parameters(), {"simulation": {"duration_s": 12.0}})
    run = run_paper(params, out=out, progress=None, scenarios=["mrac_dr"], workers=0)
    return out, run


# --------------------------------------------------------------------------------------------
# cited ids
# --------------------------------------------------------------------------------------------

def test_citation_finder_on_known_and_made_up_ids():
    text = ("see E2 and E8c (I5); V-E.4, VI.4 and V-D.6a; O.5 and O.99; R.6; E99; I0\n"
            "not ids: Eq. 6, Fig. 24, 0.5 s, V-A, x.1, E2a.b")
    found = {c.id: c.kind for c in cited_ids(text)}
    assert found["E2"] == "erratum" and found["E8c"] == "erratum"
    assert found["I5"] == "interpretation"
    assert found["V-E.4"] == found["VI.4"] == found["V-D.6a"] == "claim"
    assert found["O.5"] == "observation" and found["R.6"] == "other"
    assert not {"Eq", "6", "24", "V-A", "x.1", "a.b"} & set(found)
    unknown = {c.id for c in unknown_citations(text)}
    assert unknown == {"O.99", "R.6", "E99", "I0"}


def test_known_ids_are_the_tables():
    # E2 cites its checks E2a, E2b, ...: a prefix of table ids; a real id is never unknown
    every = " ".join(ERRATUM_IDS + INTERPRETATION_IDS + tuple(c.id for c in CLAIMS)
                     + tuple(o.id for o in OBSERVATIONS))
    assert unknown_citations(every) == ()
    assert any(i.startswith("E2") and i != "E2" for i in ERRATUM_IDS)
    assert unknown_citations("E2") == ()


def test_every_id_the_report_cites_exists(short_run):
    out, _ = short_run
    text = (out / "report.md").read_text()
    cited = cited_ids(text)
    assert {c.kind for c in cited} >= {"claim", "observation", "erratum"}
    bad = unknown_citations(text)
    assert bad == (), [f"line {c.line}: {c.id}" for c in bad]


def test_every_purpose_and_reason_cites_existing_ids():
    """What the report quotes from the tables (claim reasons, scenario purposes) cites no
    id that names nothing, whatever subset of scenarios a run shows."""
    from design.parameters import load_parameters

    texts = [c.reason for c in CLAIMS] + [o.text for o in OBSERVATIONS]
    texts += [rec.purpose + " " + rec.description for _, rec in load_parameters().scenarios]
    for text in texts:
        assert unknown_citations(text) == (), text


# --------------------------------------------------------------------------------------------
# figures listed = figures written
# --------------------------------------------------------------------------------------------

def test_report_lists_exactly_the_figures_written(short_run):
    out, run = short_run
    text = (out / "report.md").read_text()
    linked = {Path(m) for m in re.findall(r"\]\(([^)]+\.png)\)", text)}
    written = {p.relative_to(out) for p in out.rglob("*.png")}
    assert linked, "the run drew figures"
    missing = {p for p in linked if not (out / p).is_file()}
    assert not missing
    assert linked == written
    assert Path("mrac_dr/fig99_all_tracking.png") not in written   # the stale one was removed
    for o in run.outcomes:
        assert set(o.figures) == {out / p for p in written if p.parts[0] == o.name}


# --------------------------------------------------------------------------------------------
# the unreproduced list
# --------------------------------------------------------------------------------------------

def _section(text: str, title: str) -> str:
    start = text.index(f"## {title}")
    end = text.find("\n## ", start + 1)
    return text[start:end if end >= 0 else None]


def test_unreproduced_list_is_every_claim_not_reproduced(short_run):
    out, _ = short_run
    claims = json.loads((out / "claims.json").read_text())["claims"]
    expected = {c["id"] for c in claims if c["verdict"] != REPRODUCED}
    section = _section((out / "report.md").read_text(), "What is not reproduced")
    listed = set(re.findall(r"^- (\S+) \(", section, flags=re.M))
    assert listed == expected
    assert f"{len(expected)} of {len(claims)} claims" in section
    # the summary lines per verdict name the same ids
    summary = set()
    for line in re.findall(r"^\*\*[^*]+\*\* \(\d+\): (.*)$", section, flags=re.M):
        summary |= {s.strip() for s in line.split(",")}
    assert summary == expected


def test_unreproduced_list_follows_the_verdicts():
    from sim.output.report import not_reproduced, not_reproduced_section

    claims = [{"id": "V-A.1", "verdict": "reproduced"}, {"id": "V-E.4", "verdict": "partly"},
              {"id": "VI.4", "verdict": "not reproduced", "reason": "E9"},
              {"id": "V-E.6", "verdict": "not measurable"}]
    assert [d["id"] for d in not_reproduced(claims)] == ["V-E.4", "VI.4", "V-E.6"]
    text = not_reproduced_section(claims)
    assert "3 of 4 claims" in text and "V-A.1" not in text and "-- E9" in text
