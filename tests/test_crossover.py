"""Crossover picks the top-MIV matrices and the top-GQ pairs (synthetic tables)."""

import numpy as np
import pandas as pd
import pytest

from handgrasp import crossover
from handgrasp.crossover import cross, select, top_structures
from handgrasp.errors import ParameterError
from handgrasp.mcmc import Evaluation


def signs(rng, rows, cols):
    return "/".join("".join(rng.choice(list("+-0"), cols)) for _ in range(rows))


def table(n=60, seed=0):
    rng = np.random.default_rng(seed)
    return pd.DataFrame({
        "class": rng.choice(["N+1", "N+2", "N+3", "2N"], n),
        "index_signs": [signs(rng, 4, 7) for _ in range(n)],
        "thumb_signs": [signs(rng, 5, 9) for _ in range(n)],
        "index_miv": rng.uniform(0, 10, n),
        "thumb_miv": rng.uniform(0, 10, n),
    })


def test_top_structures_are_the_highest_miv():
    df = table()
    top = top_structures(df, "index", 10)
    assert list(top["rank"]) == list(range(10))
    expected = df.sort_values("index_miv", ascending=False).head(10)["index_signs"].tolist()
    assert top["signs"].tolist() == expected
    assert np.all(np.diff(top["miv"]) <= 0)
    assert set(top.columns) >= {"signs", "miv", "class", "source_row"}


def test_duplicates_count_once():
    df = table()
    best = df["index_miv"].idxmax()
    dup = df.loc[[best]].copy()
    df2 = pd.concat([df, dup], ignore_index=True)
    top = top_structures(df2, "index", 10)
    assert top["signs"].is_unique
    assert len(top_structures(df2, "index", 10, unique=False)["signs"].unique()) == 9


def test_column_permutations_count_once():
    from handgrasp.crossover import canonical_signs

    assert canonical_signs("+-0/-+-") == canonical_signs("-+0/+--") == canonical_signs("0+-/--+")
    assert canonical_signs("+-/-+") != canonical_signs("++/--")
    df = pd.DataFrame({"index_signs": ["+-+/0-+", "+-+/0+-", "-++/+0-", "++-/0--"],
                       "index_miv": [5.0, 4.0, 3.0, 2.0]})
    top = top_structures(df, "index", 3)
    assert top["signs"].tolist() == ["+-+/0-+", "+-+/0+-", "++-/0--"]  # "-++/+0-" permutes the first


def evaluate(i, t):
    a, b = sum(map(ord, i)) % 97, sum(map(ord, t)) % 89
    return Evaluation(float((a * 7 + b * 3) % 23), 3.0 if a % 5 else 1.0, 6.0)


def test_cross_and_select():
    df = table()
    it, tt = top_structures(df, "index", 10), top_structures(df, "thumb", 10)
    crossed = cross(it, tt, evaluate)
    assert len(crossed) == 100
    assert crossed[["index_signs", "thumb_signs"]].drop_duplicates().shape[0] == 100
    chosen = select(crossed, 10)
    assert chosen["design"].tolist() == list(range(10))
    feasible = crossed[crossed["floors_met"]]
    assert chosen["gq"].tolist() == sorted(feasible["gq"], reverse=True)[:10]
    assert chosen["floors_met"].all()
    plain = select(crossed, 10, require_floors=False)
    assert plain["gq"].tolist() == sorted(crossed["gq"], reverse=True)[:10]


def test_errors():
    df = table(5)
    with pytest.raises(ParameterError, match="at least"):
        top_structures(df, "index", 10)
    with pytest.raises(ParameterError, match="finger"):
        top_structures(df, "pinky", 2)
    with pytest.raises(ParameterError, match="column"):
        top_structures(df.drop(columns="thumb_miv"), "thumb", 2)


def test_round_off_does_not_change_the_selection():
    """Ties at the top (many matrices share the distal joint's palmar force cap as their MIV) are
    broken by table order, whatever the last bits of the computed values say."""
    df = table(n=40, seed=3)
    df.loc[5:24, "index_miv"] = 10.788  # 20 exact ties above every other value
    rng = np.random.default_rng(4)
    noisy = df.copy()
    noisy["index_miv"] = df["index_miv"] * (1 + 1e-15 * rng.standard_normal(len(df)))
    a, b = top_structures(df, "index", 10), top_structures(noisy, "index", 10)
    assert a["source_row"].tolist() == b["source_row"].tolist() == list(range(5, 15))
    # a real difference (1e-6 relative) still decides
    noisy.loc[20, "index_miv"] = 10.788 * (1 + 1e-6)
    assert top_structures(noisy, "index", 10)["source_row"].iloc[0] == 20


def test_ties_do_not_split_at_a_rounding_boundary():
    # 1.2345678950 sits on a 9-significant-digit rounding boundary: rounding would order these three
    # equal-up-to-round-off values by their last bits; tie groups keep them one group (table order)
    x = 1.2345678950
    g = crossover.tie_groups([x - 4e-16, x + 4e-16, x, 0.5, x * (1 - 1e-6)])
    assert g.tolist() == [0, 0, 0, 2, 1]
    with pytest.raises(ParameterError):
        crossover.tie_groups([1.0, float("nan")])


def test_tied_mivs_are_ranked_by_table_order_whatever_their_last_bits():
    rng = np.random.default_rng(1)
    base = 12.58641
    designs = pd.DataFrame({"index_signs": [f"+-{'+' * k}/0{'-' * (k + 1)}" for k in range(6)],
                            "index_miv": base * (1 + rng.uniform(-1e-15, 1e-15, 6))})
    designs.loc[5, "index_miv"] = 20.0
    top = crossover.top_structures(designs, "index", 4)
    assert top["source_row"].tolist() == [5, 0, 1, 2]
