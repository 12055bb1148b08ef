"""A page's own computations remembered on disk: read back, never stale, bad input named."""

import pickle

import pandas as pd
import pytest

from handgrasp import assumptions, cache, remembered
from handgrasp.errors import ParameterError
from handgrasp.settings import GraspModel
from handgrasp.storage import write_result

FN = assumptions.crossings  # a cheap, pure function of the package
ARGS = {"termination": (1, 2, 3), "n_joints": 3}


def test_a_value_is_computed_once_then_read_back(tmp_path):
    value = remembered.remembered(FN, results=tmp_path, **ARGS)
    assert value == FN(**ARGS)
    path = remembered.path_of(FN, ARGS, tmp_path)
    assert path.is_file() and path.parent.name == "handgrasp.assumptions.crossings"
    # a planted value (valid checksum) is what comes back: the call reads, it does not recompute
    write_result(path, pickle.dumps(("planted",)), {})
    assert remembered.remembered(FN, results=tmp_path, **ARGS) == ("planted",)
    # a damaged file (checksum no longer matches) is computed again
    path.write_bytes(b"not a pickle")
    assert remembered.remembered(FN, results=tmp_path, **ARGS) == FN(**ARGS)


def test_the_key_follows_arguments_code_and_data_but_not_workers(monkeypatch):
    base = remembered.key_of(FN, {**ARGS, "workers": 1})
    assert remembered.key_of(FN, {**ARGS, "workers": 2}) == base
    assert remembered.key_of(FN, {**ARGS, "n_joints": 4}) != base
    assert remembered.key_of(assumptions.template_alternatives, ARGS) != base
    model = GraspModel.of(None)
    assert remembered.key_of(FN, {**ARGS, "grasp_model": model}) != remembered.key_of(
        FN, {**ARGS, "grasp_model": model.replace(mu=0.6)})
    sources = cache.code_sources
    monkeypatch.setattr(cache, "code_sources", lambda fn: {**sources(fn), "assumptions.py": "edited"})
    assert remembered.key_of(FN, {**ARGS, "workers": 1}) != base
    monkeypatch.setattr(cache, "code_sources", sources)
    data = cache.data_hashes
    monkeypatch.setattr(cache, "data_hashes", lambda: {**data(), "paper_fig6.csv": "edited"})
    assert remembered.key_of(FN, {**ARGS, "workers": 1}) != base


def test_an_argument_that_cannot_be_a_key_is_named(tmp_path):
    with pytest.raises(ParameterError, match="argument 'mc' of type DataFrame cannot be part of a key"):
        remembered.remembered(assumptions.floor_effect, results=tmp_path, mc=pd.DataFrame())
    assert not (tmp_path / remembered.REMEMBERED_DIR).exists()
