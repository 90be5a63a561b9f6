"""``antplan reproduce --domain restaurant --scale smoke`` end to end (the restaurant's own sizes,
the follow-up's family task mix and annealing), and the scales of :func:`scale_for`."""

import json
import time
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from antplan.core.errors import AntplanError
from antplan.domains import get_domain
from antplan.domains.restaurant.tasks import Task
from antplan.domains.restaurant.world import mix_counts
from antplan.experiments import evaluate as ev
from antplan.experiments.report import ordered
from antplan.experiments.reproduce import SCALES, Scale, reproduce, scale_for

REPORT_FILES = ("table.md", "table.csv", "summary.json", "cost_by_index.png", "example.png")
FAMILIES = ("service", "solid", "cleaning", "clear", "organising")


# -- scale_for ----------------------------------------------------------------------------------
@pytest.mark.parametrize("bad", ["huge", "Smoke", "", "small "])
def test_scale_for_rejects_an_unknown_scale_with_one_line(bad):
    for domain in ("blockworld", "restaurant"):
        with pytest.raises(AntplanError) as caught:
            scale_for(bad, domain)
        message = str(caught.value)
        assert "\n" not in message and f"'{bad}'" in message
        assert all(name in message for name in SCALES)


def test_the_blockworld_scales_are_unchanged():
    for name, scale in SCALES.items():
        assert scale_for(name, "blockworld") == scale
        assert scale_for(name) == scale
        assert scale.task_mix == "ptau" and scale.prep_method == "hill-climb"


def test_the_restaurant_scales_are_the_domains_overrides():
    own = get_domain("restaurant").reproduce_scales
    assert set(own) == set(SCALES)
    for name in SCALES:
        scale = scale_for(name, "restaurant")
        assert isinstance(scale, Scale) and scale.name == name
        for field, value in own[name].items():
            want = tuple(value) if isinstance(value, list) else value
            assert getattr(scale, field) == want, (name, field)
        untouched = [f for f in vars(SCALES[name]) if f not in own[name] and f != "name"]
        for field in untouched:
            assert getattr(scale, field) == getattr(SCALES[name], field), (name, field)
        assert scale.task_mix == "family" and scale.prep_method == "anneal"
        assert scale.candidates == "followup:1" and SCALES[name].candidates == "alg1"
        assert scale != SCALES[name]


def test_scale_for_names_an_unknown_override_field(monkeypatch):
    domain = get_domain("restaurant")
    bad = {**domain.reproduce_scales, "smoke": {"lenght": 3}}
    monkeypatch.setattr(domain, "reproduce_scales", bad)
    with pytest.raises(AntplanError, match=r"^restaurant reproduce_scales\.smoke: .*lenght"):
        scale_for("smoke", "restaurant")
    assert scale_for("small", "restaurant").length == bad["small"]["length"]


# -- the whole pipeline -----------------------------------------------------------------------
@pytest.mark.reproduce
def test_reproduce_restaurant_smoke_end_to_end(tmp_path, capsys):
    scale = scale_for("smoke", "restaurant")
    out = tmp_path / "restaurant-smoke"
    t0 = time.perf_counter()
    summary = reproduce(scale, out, workers=1, domain="restaurant")
    took = time.perf_counter() - t0
    with capsys.disabled():
        print(f"\nreproduce --domain restaurant --scale smoke: {took:.1f} s")

    report = out / "report"
    for name in REPORT_FILES:
        assert (report / name).stat().st_size > 0, name
    assert json.loads((report / "summary.json").read_text()) == json.loads(json.dumps(summary))
    table = summary["table"]
    assert [e["planner"] for e in table] == ordered(scale.policies)  # report order
    n_envs = scale.eval_envs[1] - scale.eval_envs[0]
    for e in table:
        envs = min(n_envs, scale.oracle_envs) if e["planner"].startswith("oracle") else n_envs
        assert e["environments"] == envs and e["sequences"] == envs * scale.sequences
        assert e["tasks"] == envs * scale.sequences * scale.length, e["planner"]
        assert np.isfinite(e["avg_cost"]) and e["avg_cost"] > 0

    recorded = json.loads((out / "scale.json").read_text())
    assert recorded["task_mix"] == "family" and recorded["prep_method"] == "anneal"
    assert recorded["length"] == scale.length == 8
    assert recorded["candidates"] == "followup:1"

    doc = json.loads((out / "results" / "config.json").read_text())["config"]
    assert doc["domain"] == "restaurant"
    assert doc["task_mix"] == "family" and doc["prep_method"] == "anneal"
    assert doc["planners"] == list(scale.policies) and doc["length"] == scale.length
    assert doc["prep_iterations"] == scale.prep_iterations
    assert doc["candidates"] == "followup:1"  # the scale's generator reaches the evaluation
    cfg = ev.load_config(out / "results")
    assert (cfg.domain, cfg.task_mix, cfg.prep_method) == ("restaurant", "family", "anneal")

    _check_sequences(out, scale, cfg, table)


def _check_sequences(out, scale, cfg, table) -> None:
    """Every sequence: ``length`` tasks with the family mix, the same for every policy; the
    prep policies prepared (on their first row), the others did not."""
    rows = ev.load_rows(out / "results")
    want_mix = dict(zip(FAMILIES, mix_counts(scale.length), strict=True))
    sequences = {}
    for env_seed, seq, index, planner, task in zip(
        rows["env"], rows["sequence"], rows["index"], rows["planner"], rows["task"], strict=True
    ):
        sequences.setdefault((int(env_seed), int(seq), planner), {})[int(index)] = task
    assert len(sequences) == sum(e["sequences"] for e in table)
    by_sequence = {}
    for (env_seed, seq, _), tasks in sequences.items():
        assert sorted(tasks) == list(range(scale.length))
        ordered = [tasks[i] for i in range(scale.length)]
        assert by_sequence.setdefault((env_seed, seq), ordered) == ordered  # paired
        counts = Counter(Task.parse(t).family for t in ordered)
        assert {f: counts.get(f, 0) for f in FAMILIES} == want_mix, ordered
    for (env_seed, seq), ordered in by_sequence.items():
        env = cfg.generate(env_seed)
        _, drawn = ev.sequence_setup(cfg, env, seq)
        assert [str(t) for t in drawn] == ordered
    first = rows["index"] == 0
    for planner in scale.policies:
        mine = rows["planner"] == planner
        if planner.startswith("prep") or planner == "oracle-prep":
            assert (rows["prep_cost"][mine & ~first] == 0).all()
        else:
            assert (rows["prep_cost"][mine] == 0).all()


@pytest.mark.parametrize(
    "flags, want", [([], None), (["--candidates", "alg1"], "alg1"), (["--candidates", "followup"],
                                                                     "followup:1")]
)  # fmt: skip
def test_the_command_passes_candidates_only_when_given(tmp_path, monkeypatch, flags, want):
    """``antplan reproduce`` leaves the generator to the scale (restaurant: ``followup:1``)
    unless ``--candidates`` names one, spelled canonically."""
    from antplan.cli import main
    from antplan.experiments import reproduce as module

    seen = {}

    def fake(scale, out, **kw):
        seen.update(kw, scale=scale)
        (Path(out) / "report").mkdir(parents=True)
        (Path(out) / "report" / "table.md").write_text("table\n")
        return {}

    monkeypatch.setattr(module, "reproduce", fake)
    out = tmp_path / "r"
    argv = ["reproduce", "--domain", "restaurant", "--scale", "smoke", "-o", str(out), *flags]
    assert main(argv) == 0
    assert seen["candidates"] == want and seen["scale"].candidates == "followup:1"
