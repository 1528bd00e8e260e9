"""Theory layer: the geometry of valuation-induced path selection (paper sec. 5).

Numeric helpers behind the theory notebook, all computed from one real belief and
start with the package's information and risk functions:

- :func:`rank_paths`: every candidate path with its value and rank under several
  objectives (paper fig. concept (c));
- :func:`prelec_curves`: ``w_alpha(p)`` for a few ``alpha`` (fig. prelec_weighting);
- :func:`pair_values`, :func:`preference_grid`, :func:`switching_curve`: the two-path
  comparison ``J_1 - J_2 = dB_alpha - eta dW_alpha`` and its switching boundary
  ``eta*(alpha) = dB_alpha / dW_alpha`` (eqs. delta_b, delta_w, eta_star, Prop. 1);
- :func:`select_pair`: a deterministic search for an informative pair of real paths;
- :func:`transformed_points`, :func:`pareto_front`, :func:`supporting_lines`: the
  transformed tradeoff set ``P_alpha`` of eq. transformed_tradeoff_set, its upper-left
  Pareto frontier and the maximisers of ``J = b - eta r`` (Prop. 2);
- :func:`theory_dataset`: all of it as one :class:`xarray.Dataset`.

Ties are broken like the planner: among values within
:data:`hazardval.model.planner.TIE_TOLERANCE` of the best, the path whose action sequence
comes first in lexicographic order (stay, N, S, E, W, ...) wins.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import InputError
from ..model.validation import check_int, check_real, check_sequence
from ..model.information import behavioral_information_gain, failure_risk, prelec_weight
from ..model.objectives import evaluate, parse_objective
from ..model.planner import TIE_TOLERANCE, sequence_rank  # sequence_rank: one rank, the planner's
from .pareto import nondominated_mask
from .paths import candidate_paths, information_column

__all__ = [
    "objective_column",
    "information_column",
    "objective_information_column",
    "distinct_rows",
    "sequence_rank",
    "rank_paths",
    "top_paths",
    "prelec_curves",
    "pair_values",
    "preference_grid",
    "switching_curve",
    "select_pair",
    "transformed_points",
    "pareto_front",
    "supporting_lines",
    "transformed_set",
    "theory_dataset",
]


def objective_column(label) -> str:
    """A column-name friendly version of an objective label (``behavioral_alpha0p8_eta2``).

    No dots, brackets or commas, so it is also a valid Vega-Lite field name.
    """
    text = parse_objective(label).label
    for old, new in (("(", "_"), (")", ""), (",", "_"), ("=", ""), (".", "p"), ("-", "m")):
        text = text.replace(old, new)
    return text


def objective_information_column(m) -> str:
    """The candidate-path column holding the information objective ``m`` scores.

    ``"shannon_information"``, or :func:`information_column` of its ``(alpha, beta)``
    for an objective valuing Behavioral information (:attr:`hazardval.Objective.gain_kind`).
    """
    behavioral, alpha, beta = parse_objective(m).gain_kind
    return information_column(alpha, beta) if behavioral else "shannon_information"


def distinct_rows(frame, columns, *, decimals, by=()):
    """The first row (in ``frame``'s order) of each distinct rounded value of ``columns``.

    Values are compared after rounding to ``decimals``, within each group of the ``by``
    columns. Column ``n_tied`` counts the rows sharing each kept row's values.
    """
    keys = [f"_distinct{i}" for i in range(len(columns))]
    frame = frame.assign(**{k: frame[c].round(decimals) for k, c in zip(keys, columns)})
    keys = [*by, *keys]
    frame = frame.assign(n_tied=frame.groupby(keys, sort=False, dropna=False)[keys[0]].transform("size"))
    return frame.drop_duplicates(keys).drop(columns=keys[len(by):])


def _order(values, ranks):
    """Indices sorting ``values`` descending with the planner's tie rule (``-inf`` last)."""
    values = np.asarray(values, dtype=np.float64)
    ranks = np.asarray(ranks)
    order = list(np.lexsort((ranks, -values)))
    # Merge values within the tie tolerance of the group's best: then rank decides.
    out = []
    i = 0
    while i < len(order):
        j = i
        head = values[order[i]]
        while j + 1 < len(order) and np.isfinite(head) and head - values[order[j + 1]] <= TIE_TOLERANCE:
            j += 1
        group = sorted(order[i:j + 1], key=lambda k: ranks[k])
        out.extend(group)
        i = j + 1
    return np.array(out, dtype=np.int64)


def _reals(name, values, *, low=None, low_open=False):
    """``values`` (a sequence or one number) as a non-empty 1-d float array, entries checked."""
    return np.array(check_sequence(name, values, check_real, kind="real numbers", scalar=True, low=low,
                                 low_open=low_open), dtype=np.float64)


def check_alphas(values, name="alphas") -> np.ndarray:
    """Prelec exponents: one number or a non-empty sequence, each in (0, inf)."""
    return _reals(name, values, low=0.0, low_open=True)


def check_etas(values, name="etas") -> np.ndarray:
    """Risk sensitivities: one number or a non-empty sequence, each in [0, inf)."""
    return _reals(name, values, low=0.0)


def alpha_eta_grid(alpha_min, alpha_max, alpha_step, eta_min, eta_max, eta_step) -> tuple:
    """The alpha x eta grid of the preference map and the switching curve, ends included.

    Checked by the rules of :func:`select_pair` and :func:`preference_grid`, which read it:
    ``0 < alpha_min <= alpha_max``, ``0 <= eta_min <= eta_max``, ``eta_max > 0``, steps > 0.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        The alphas and the etas (rounded to 10 decimals, so that 0.1 + 0.2 is 0.3).
    """
    alpha_min = check_real("alpha_min", alpha_min, low=0.0, low_open=True)
    alpha_max = check_real("alpha_max", alpha_max, low=alpha_min)
    eta_min = check_real("eta_min", eta_min, low=0.0)
    eta_max = check_real("eta_max", eta_max, low=eta_min, low_open=eta_min == 0.0)
    alpha_step = check_real("alpha_step", alpha_step, low=0.0, low_open=True)
    eta_step = check_real("eta_step", eta_step, low=0.0, low_open=True)
    alphas = np.round(np.arange(alpha_min, alpha_max + alpha_step / 2, alpha_step), 10)
    etas = np.round(np.arange(eta_min, eta_max + eta_step / 2, eta_step), 10)
    return check_alphas(alphas), check_etas(etas)


def rank_paths(belief, lethality, start, objectives, *, horizon=5, connectivity=4, p_tp=0.9, p_fp=0.05):
    """Every distinct candidate path with its value and rank under each objective.

    Parameters
    ----------
    belief : (n, n) array_like
        Hazard marginals.
    lethality : float or (n, n) array_like
    start : int or (row, col)
    objectives : sequence of str or Objective
        Objectives to rank by (e.g. ``["shannon", "behavioral(alpha=0.8,eta=2)"]``).
    horizon, connectivity, p_tp, p_fp
        As in :func:`hazardval.plan`.

    Returns
    -------
    pandas.DataFrame
        ``path`` (row id), the columns of :func:`hazardval.candidate_paths` (with
        ``sequence_rank``, without ``behavioral_information``) with one
        :func:`information_column` per Behavioral ``(alpha, beta)`` used, and per objective
        ``m`` (named by :func:`objective_column`): ``J_<m>`` (``-inf`` when infeasible),
        ``rank_<m>`` (1 is the planner's choice; ``NaN`` when infeasible).
        ``attrs["objectives"]`` maps labels to column names and ``attrs["sensor"]`` records
        ``p_tp`` and ``p_fp`` (read by :func:`select_pair`).
    """
    if isinstance(objectives, str):
        objectives = [objectives]
    chosen = [parse_objective(m) for m in objectives]
    if not chosen:
        raise InputError("objectives must not be empty")
    # One Behavioral-information column per (alpha, beta) used, in the objectives' order.
    pairs = list(dict.fromkeys(tuple(m.gain_kind[1:]) for m in chosen if m.gain_kind[0]))
    table = candidate_paths(belief, lethality, start, horizon=horizon, connectivity=connectivity,
                            p_tp=p_tp, p_fp=p_fp, behavioral=pairs)
    table.insert(0, "path", np.arange(len(table)))
    ranks = table["sequence_rank"].to_numpy()
    names = {}
    for m in chosen:
        name = objective_column(m)
        names[m.label] = name
        values = evaluate(m, table[objective_information_column(m)].to_numpy(), table["failure_risk"].to_numpy())
        order = _order(values, ranks)
        rank = np.empty(len(table))
        rank[order] = np.arange(1, len(table) + 1)
        rank[~np.isfinite(values)] = np.nan
        table[f"J_{name}"] = values
        table[f"rank_{name}"] = rank
    table.attrs["objectives"] = names
    table.attrs["sensor"] = {"p_tp": float(p_tp), "p_fp": float(p_fp)}
    return table


def top_paths(table, k=3, *, distinct=True, decimals=9):
    """The ``k`` best paths of each objective of a :func:`rank_paths` table (long format).

    Parameters
    ----------
    table : pandas.DataFrame
        A :func:`rank_paths` table.
    k : int, default 3
    distinct : bool, default True
        Count paths with the same (information, risk) values (to ``decimals``) once:
        the ``k`` best distinct *values*, each shown by its planner-preferred path, with
        ``n_tied`` the number of paths sharing it. Otherwise the ``k`` best paths.

    Returns
    -------
    pandas.DataFrame
        Columns ``objective``, ``rank`` (1..k), ``path``, ``actions``, ``information``
        (the one the objective uses), ``shannon_information``, ``failure_risk``, ``J``,
        ``n_tied``.
    """
    import pandas as pd

    k = check_int("k", k, low=1)
    decimals = check_int("decimals", decimals, low=0)
    if "objectives" not in getattr(table, "attrs", {}):
        raise InputError("table must be a rank_paths table (attrs['objectives'] is missing)")
    rows = []
    for label, name in table.attrs["objectives"].items():
        info_column = objective_information_column(label)
        ordered = table[table[f"rank_{name}"].notna()].sort_values(f"rank_{name}")
        if distinct:
            ordered = distinct_rows(ordered, [info_column, "failure_risk"], decimals=decimals)
        for rank, (_, row) in enumerate(ordered.head(k).iterrows(), start=1):
            rows.append({
                "objective": label,
                "rank": rank,
                "path": int(row["path"]),
                "actions": row["actions"],
                "information": float(row[info_column]),
                "shannon_information": float(row["shannon_information"]),
                "failure_risk": float(row["failure_risk"]),
                "J": float(row[f"J_{name}"]),
                "n_tied": int(row["n_tied"]) if distinct else 1,
            })
    return pd.DataFrame(rows)


def prelec_curves(alphas, *, beta=1.0, points=201):
    """``w_{alpha,beta}(p)`` on a grid of ``p`` in [0, 1] for each ``alpha`` (long format).

    Returns
    -------
    pandas.DataFrame
        Columns ``alpha``, ``p``, ``w``.
    """
    import pandas as pd

    alphas = check_alphas(alphas)
    beta = check_real("beta", beta, low=0.0, low_open=True)
    points = check_int("points", points, low=2)
    p = np.linspace(0.0, 1.0, points)
    frames = [pd.DataFrame({"alpha": float(a), "p": p, "w": prelec_weight(p, a, beta)}) for a in alphas]
    return pd.concat(frames, ignore_index=True)


def _behavioral_terms(belief, cells, risks, alphas, beta, p_tp, p_fp):
    """``(I_B, w)``, each ``(paths, alphas)``, of paths given by their cells and failure risks.

    One per-cell gain map per alpha (a path's ``I_B`` sums it over its cells) and one
    Prelec weighting per alpha of all the risks at once.
    """
    gain_maps = [np.asarray(behavioral_information_gain(belief, a, beta, p_tp, p_fp)).ravel() for a in alphas]
    info = np.array([[g[c].sum() for g in gain_maps] for c in cells], dtype=np.float64).reshape(len(cells), len(alphas))
    risks = np.asarray(risks, dtype=np.float64)
    w = np.array([np.asarray(prelec_weight(risks, a, beta)) for a in alphas], dtype=np.float64).reshape(len(alphas), -1)
    return info, w.T


def pair_values(belief, lethality, cells1, cells2, alphas, *, beta=1.0, p_tp=0.9, p_fp=0.05):
    """The two-path terms of Prop. 1 for each ``alpha``.

    Parameters
    ----------
    belief, lethality
        As in :func:`hazardval.plan`.
    cells1, cells2 : sequence of int
        The unique entered cells of path 1 (the riskier one) and path 2.
    alphas : sequence of float

    Returns
    -------
    pandas.DataFrame
        Columns ``alpha``, ``I_B1``, ``I_B2``, ``R1``, ``R2``, ``w1``, ``w2``, ``dB``
        (eq. delta_b), ``dW`` (eq. delta_w) and ``eta_star = dB / dW`` (eq. eta_star;
        ``NaN`` where ``dW = 0``). ``eta_star`` is the boundary of Prop. 1 only where
        ``dB > 0`` and ``dW > 0``; a negative value means path 2 is preferred for every
        ``eta >= 0``.
    """
    import pandas as pd

    alphas = check_alphas(alphas)
    beta = check_real("beta", beta, low=0.0, low_open=True)
    belief = np.asarray(belief, dtype=np.float64)
    cells = [np.unique(np.asarray(c, dtype=np.int64)) for c in (cells1, cells2)]
    risks = [failure_risk(belief, lethality, c) for c in cells]
    info, w = _behavioral_terms(belief, cells, risks, alphas, beta, p_tp, p_fp)
    rows = []
    for j, a in enumerate(alphas):
        b1, b2, w1, w2 = float(info[0, j]), float(info[1, j]), float(w[0, j]), float(w[1, j])
        dB, dW = b1 - b2, w1 - w2
        rows.append({"alpha": float(a), "I_B1": b1, "I_B2": b2, "R1": risks[0], "R2": risks[1], "w1": w1, "w2": w2,
                     "dB": dB, "dW": dW, "eta_star": dB / dW if dW != 0 else math.nan})
    return pd.DataFrame(rows)


def preference_grid(belief, lethality, cells1, cells2, alphas, etas, *, beta=1.0, p_tp=0.9, p_fp=0.05, terms=None):
    """``J_{alpha,eta}(path 1) - J_{alpha,eta}(path 2) = dB_alpha - eta dW_alpha`` on a grid.

    Positive: the planner prefers path 1 (more informative, riskier); negative: path 2
    (paper fig. theory_geometry (a)).

    Parameters
    ----------
    terms : pandas.DataFrame, optional
        The :func:`pair_values` (or :func:`switching_curve`) table of these inputs, reused
        instead of computed again; its ``alpha`` column must be ``alphas``.

    Returns
    -------
    xarray.DataArray
        ``difference`` over dims ``(alpha, eta)``.
    """
    import xarray as xr

    etas = check_etas(etas)
    if terms is None:
        terms = pair_values(belief, lethality, cells1, cells2, alphas, beta=beta, p_tp=p_tp, p_fp=p_fp)
    elif not np.array_equal(terms["alpha"].to_numpy(dtype=np.float64), check_alphas(alphas)):
        raise InputError("terms must be the pair_values table of these alphas (its alpha column differs)")
    values = terms["dB"].to_numpy()[:, None] - etas[None, :] * terms["dW"].to_numpy()[:, None]
    return xr.DataArray(values, dims=("alpha", "eta"),
                        coords={"alpha": terms["alpha"].to_numpy(), "eta": etas}, name="difference",
                        attrs={"description": "J(path 1) - J(path 2) = dB_alpha - eta dW_alpha"})


def switching_curve(belief, lethality, cells1, cells2, alphas, **options):
    """The switching boundary ``eta*(alpha) = dB_alpha / dW_alpha`` (eq. eta_star).

    Same output as :func:`pair_values` with a column ``regime``: ``"switch"`` where
    ``dB > 0`` and ``dW > 0`` (path 1 below ``eta*``, path 2 above), ``"path 2"`` where
    path 2 is preferred for every ``eta >= 0`` and ``"path 1"`` where path 1 is.
    """
    terms = pair_values(belief, lethality, cells1, cells2, alphas, **options)
    regime = np.where((terms["dB"] > 0) & (terms["dW"] > 0), "switch",
                      np.where(terms["dB"] <= 0, "path 2", "path 1"))
    terms["regime"] = regime
    return terms


def _table_sensor(table, *, p_tp=None, p_fp=None):
    """``{"p_tp", "p_fp"}`` of a :func:`rank_paths` table: its recorded sensor, checked against the given one.

    Without a recorded sensor both values must be given: no sensor is assumed.
    """
    given = {key: None if value is None else check_real(key, value, low=0.0, high=1.0)
             for key, value in (("p_tp", p_tp), ("p_fp", p_fp))}
    recorded = getattr(table, "attrs", {}).get("sensor")
    if recorded is None:
        missing = [key for key, value in given.items() if value is None]
        if missing:
            raise InputError(f"{' and '.join(missing)} must be given: the table records no sensor "
                                 "(attrs['sensor'] of rank_paths is missing)")
        return given
    for key, value in given.items():
        if value is not None and value != recorded[key]:
            raise InputError(f"{key} must be the table's ({recorded[key]:g}, from rank_paths); got {value:g}")
    return {"p_tp": recorded["p_tp"], "p_fp": recorded["p_fp"]}


def select_pair(belief, lethality, table, alphas, *, beta=1.0, p_tp=None, p_fp=None, eta_max=8.0,
                information="shannon_information", candidates=None):
    """Pick a real pair of candidate paths whose preference map is informative.

    Path 1 has more ``information`` and more failure risk than path 2. Among the pairs
    of ``candidates`` (default: the upper-left Pareto set of ``(failure_risk,
    information)`` without paths of zero information), a pair scores by, in order: the number of ``alphas`` where the
    switching boundary ``eta*`` lies inside ``(0, eta_max)``; whether ``eta*(alpha)`` is
    non-monotone there (an interior extremum exceeding both ends, or below both, by at
    least 5% of the range of ``eta*``); the range of ``eta*`` (max - min).
    Ties go to the pair found first. Paths with equal (risk, information) count once
    (the planner-preferred one).

    Parameters
    ----------
    belief, lethality
        The belief and lethality the table was computed from.
    table : pandas.DataFrame
        A :func:`rank_paths` table.
    alphas : sequence of float
    beta : float, default 1
        Prelec ``beta`` of ``I_B`` and ``w`` (as in :func:`pair_values`).
    p_tp, p_fp : float, optional
        Sensor of ``I_B``; default: those the table was computed with
        (``table.attrs["sensor"]`` of :func:`rank_paths`). Values differing from the
        table's raise: the table's ``information`` would not match. A table without
        ``attrs["sensor"]`` (pandas drops ``attrs`` in some operations) needs both.
    eta_max : float, default 8
    information : str, default ``"shannon_information"``
        The table column ordering path 1 above path 2.
    candidates : sequence of int, optional
        Row ids (``path``) to pair up.

    Returns
    -------
    dict
        ``path1``, ``path2`` (row ids), ``cells1``, ``cells2``, ``inside`` (count of
        alphas), ``nonmonotone`` (bool), ``spread``.
    """
    alphas = check_alphas(alphas)
    beta = check_real("beta", beta, low=0.0, low_open=True)
    eta_max = check_real("eta_max", eta_max, low=0.0, low_open=True)
    for column in ("path", "cells", "sequence_rank", "failure_risk", information):
        if column not in table:
            raise InputError(f"table must be a rank_paths table with column {column!r}")
    sensor = _table_sensor(table, p_tp=p_tp, p_fp=p_fp)
    if candidates is not None:
        candidates = [check_int(f"candidates[{i}]", p, low=0, high=len(table) - 1) for i, p in enumerate(candidates)]
    if candidates is None:
        mask = pareto_front(table["failure_risk"].to_numpy(), table[information].to_numpy())
        mask &= table[information].to_numpy() > 0  # the all-stay path makes a dull pair
        front = table.loc[mask].sort_values("sequence_rank")
        candidates = distinct_rows(front, ["failure_risk", information], decimals=12)["path"].tolist()
    rows = table.set_index("path")
    belief = np.asarray(belief, dtype=np.float64)
    # Per-alpha gain maps once, then every path's I_B is a sum; the risks are the table's.
    risks = rows.loc[candidates, "failure_risk"].to_numpy(dtype=np.float64)
    info, w = _behavioral_terms(belief, [np.array(rows.loc[p, "cells"], dtype=np.int64) for p in candidates], risks,
                                alphas, beta, sensor["p_tp"], sensor["p_fp"])
    values = {p: (info[i], w[i], risks[i]) for i, p in enumerate(candidates)}
    best, best_key = None, None
    for p1 in candidates:
        for p2 in candidates:
            if not (rows.loc[p1, information] > rows.loc[p2, information]
                    and values[p1][2] > values[p2][2]):
                continue
            dB = values[p1][0] - values[p2][0]
            dW = values[p1][1] - values[p2][1]
            with np.errstate(divide="ignore", invalid="ignore"):
                eta = np.where(dW > 0, dB / dW, np.nan)
            inside = np.isfinite(eta) & (eta > 0) & (eta < eta_max)
            count = int(inside.sum())
            nonmonotone = False
            spread = 0.0
            if count >= 3:
                e = eta[inside]
                spread = float(e.max() - e.min())
                # An interior extremum standing out by >= 5% of the range of eta*.
                bump = max(e.max() - max(e[0], e[-1]), min(e[0], e[-1]) - e.min())
                nonmonotone = bool(spread > 0 and bump >= 0.05 * spread)
            key = (count, nonmonotone, spread)
            if best_key is None or key > best_key:
                best, best_key = (p1, p2), key
    if best is None:
        raise InputError("no pair of candidate paths with path 1 more informative and riskier than path 2")
    p1, p2 = best
    return {"path1": int(p1), "path2": int(p2), "cells1": tuple(rows.loc[p1, "cells"]),
            "cells2": tuple(rows.loc[p2, "cells"]), "inside": best_key[0], "nonmonotone": best_key[1],
            "spread": best_key[2]}


def pareto_front(risk, information, *, decimals=12):
    """Mask of the upper-left Pareto set of points ``(risk, information)``.

    A point is on it when no other point has ``risk' <= risk`` and ``information' >=
    information`` with one of them strict (less risk, more information). Duplicated
    points are all kept. Coordinates are compared after rounding to ``decimals`` (None:
    exactly), so that equal sums added in different orders stay tied, as in the
    planner's tie rule (:func:`~hazardval.analysis.pareto.nondominated_mask`, the sweeps' rule).
    """
    risk = np.asarray(risk, dtype=np.float64)
    information = np.asarray(information, dtype=np.float64)
    if risk.ndim != 1 or risk.shape != information.shape:
        raise InputError(f"risk and information must be 1-d arrays of one length; got shapes {risk.shape} and "
                         f"{information.shape}")
    if decimals is not None:
        decimals = check_int("decimals", decimals, low=0)
        risk, information = np.round(risk, decimals), np.round(information, decimals)
    return nondominated_mask(information, risk)


def transformed_points(table, alpha, *, beta=1.0):
    """The transformed tradeoff set ``P_alpha`` (eq. transformed_tradeoff_set) of a path table.

    Parameters
    ----------
    table : pandas.DataFrame
        A :func:`rank_paths` table (or a :func:`hazardval.candidate_paths` table with a
        ``path`` column) holding the Behavioral information of this ``(alpha, beta)`` in
        column :func:`information_column`, ``failure_risk`` and ``sequence_rank``.
    alpha, beta : float

    Returns
    -------
    pandas.DataFrame
        Columns ``path``, ``alpha``, ``w_risk`` (``w_alpha(R_fail)``), ``I_B``,
        ``failure_risk``, ``sequence_rank``, ``pareto`` (upper-left Pareto set of
        ``(w_risk, I_B)``).
    """
    import pandas as pd

    column = information_column(alpha, beta)  # checks alpha and beta
    if column not in table:
        # Never another column (such as behavioral_information, whose alpha the table does not record).
        raise InputError(f"table must hold column {column!r} (the I_B of alpha={alpha:g}, beta={beta:g}: "
                             f"candidate_paths(..., behavioral=[({alpha:g}, {beta:g})]) or rank_paths computes it)")
    for needed in ("path", "failure_risk", "sequence_rank"):
        if needed not in table:
            raise InputError(f"table must be a rank_paths table with column {needed!r}")
    w = np.asarray(prelec_weight(table["failure_risk"].to_numpy(), alpha, beta))
    out = pd.DataFrame({
        "path": table["path"].to_numpy(),
        "alpha": float(alpha),
        "w_risk": w,
        "I_B": table[column].to_numpy(),
        "failure_risk": table["failure_risk"].to_numpy(),
        "sequence_rank": table["sequence_rank"].to_numpy(),
    })
    out["pareto"] = pareto_front(out["w_risk"].to_numpy(), out["I_B"].to_numpy())
    return out


def supporting_lines(points, etas):
    """Maximisers of ``J = I_B - eta w_alpha(R)`` over transformed points and their lines.

    Parameters
    ----------
    points : pandas.DataFrame
        A :func:`transformed_points` table (one ``alpha``).
    etas : sequence of float

    Returns
    -------
    pandas.DataFrame
        One row per ``eta``: ``alpha``, ``eta``, ``path`` (the maximiser, planner tie
        rule), ``w_risk``, ``I_B``, ``J`` (the maximum), and the supporting line ``I_B =
        J + eta r`` through ``r = 0`` (``y0 = J``) and ``r = 1`` (``y1 = J + eta``).
    """
    import pandas as pd

    etas = check_etas(etas)
    if len(points) == 0:
        raise InputError("points must not be empty")
    rows = []
    b = points["I_B"].to_numpy()
    r = points["w_risk"].to_numpy()
    ranks = points["sequence_rank"].to_numpy()
    for eta in etas:
        values = b - float(eta) * r
        k = int(_order(values, ranks)[0])
        rows.append({"alpha": float(points["alpha"].iloc[0]), "eta": float(eta),
                     "path": int(points["path"].iloc[k]), "w_risk": float(r[k]), "I_B": float(b[k]),
                     "J": float(values[k]), "y0": float(values[k]), "y1": float(values[k] + eta)})
    return pd.DataFrame(rows)


def transformed_set(belief, lethality, start, alphas, etas, *, beta=1.0, horizon=5, connectivity=4, p_tp=0.9,
                    p_fp=0.05):
    """Transformed points and supporting lines of every candidate path for several alphas.

    Returns
    -------
    (pandas.DataFrame, pandas.DataFrame)
        :func:`transformed_points` rows of all ``alphas`` and the
        :func:`supporting_lines` of each alpha for ``etas``.
    """
    import pandas as pd

    alphas = check_alphas(alphas)
    etas = check_etas(etas)
    beta = check_real("beta", beta, low=0.0, low_open=True)
    table = candidate_paths(belief, lethality, start, horizon=horizon, connectivity=connectivity, p_tp=p_tp,
                            p_fp=p_fp, behavioral=[(alpha, beta) for alpha in alphas])
    table.insert(0, "path", np.arange(len(table)))
    points, lines = [], []
    for alpha in alphas:
        pts = transformed_points(table, alpha, beta=beta)
        points.append(pts)
        lines.append(supporting_lines(pts, etas))
    return pd.concat(points, ignore_index=True), pd.concat(lines, ignore_index=True)


def theory_dataset(paths, *, belief=None, hazards=None, prelec=None, grid=None, curve=None, points=None,
                   lines=None, attrs=None):
    """Collect the theory tables into one :class:`xarray.Dataset` (for netCDF).

    Parameters
    ----------
    paths : pandas.DataFrame
        A :func:`rank_paths` table: variables over dim ``path`` (``cells`` and ``actions``
        as strings, ``-inf`` objective values kept).
    belief, hazards : (n, n) array_like, optional
        Over dims ``(row, col)``.
    prelec : pandas.DataFrame, optional
        :func:`prelec_curves` output: ``w`` over ``(prelec_alpha, p)``.
    grid : xarray.DataArray, optional
        :func:`preference_grid` output: ``difference`` over ``(alpha, eta)``.
    curve : pandas.DataFrame, optional
        :func:`switching_curve` output over ``alpha`` (same alphas as ``grid``).
    points : pandas.DataFrame, optional
        :func:`transformed_points` rows of several alphas: over ``(frontier_alpha, path)``.
    lines : pandas.DataFrame, optional
        :func:`supporting_lines` rows: over ``(frontier_alpha, frontier_eta)``.
    attrs : dict, optional
        Dataset attributes (non-scalar values are stored as JSON).
    """
    import json

    import xarray as xr

    if "path" not in getattr(paths, "columns", ()):
        raise InputError("paths must be a rank_paths table (a DataFrame with column 'path')")
    data = {}
    table = paths.set_index("path")
    for column in table.columns:
        values = table[column]
        if column == "cells":
            values = values.map(lambda c: ",".join(str(int(v)) for v in c))
        if values.dtype == object:
            values = values.astype(str)
        data[column] = (("path",), values.to_numpy())
    ds = xr.Dataset(data, coords={"path": table.index.to_numpy()})
    if belief is not None:
        ds["belief"] = (("row", "col"), np.asarray(belief, dtype=np.float64))
    if hazards is not None:
        ds["hazards"] = (("row", "col"), np.asarray(hazards).astype(np.int8))
    if prelec is not None:
        w = prelec.set_index(["alpha", "p"])["w"].to_xarray().rename(alpha="prelec_alpha")
        ds["prelec_w"] = w
    if grid is not None:
        ds["preference"] = grid.rename("preference")
    if curve is not None:
        c = curve.set_index("alpha")
        for column in c.columns:
            values = c[column]
            ds[f"pair_{column}"] = (("alpha",), values.astype(str).to_numpy() if values.dtype == object
                                    else values.to_numpy())
        if grid is None:
            ds = ds.assign_coords(alpha=c.index.to_numpy())
    if points is not None:
        p = points.rename(columns={"alpha": "frontier_alpha"}).set_index(["frontier_alpha", "path"])
        for column in ("w_risk", "I_B", "pareto"):
            values = p[column].astype(np.int8) if column == "pareto" else p[column]
            ds[f"frontier_{column}"] = values.to_xarray()
    if lines is not None:
        q = lines.rename(columns={"alpha": "frontier_alpha", "eta": "frontier_eta"}).set_index(
            ["frontier_alpha", "frontier_eta"])
        for column in ("path", "w_risk", "I_B", "J"):
            ds[f"support_{column}"] = q[column].to_xarray()
    for key, value in (attrs or {}).items():
        if isinstance(value, (bool, np.bool_)):
            value = int(value)
        if not isinstance(value, (int, float, str, np.integer, np.floating)):
            value = json.dumps(value, default=lambda v: v.tolist() if hasattr(v, "tolist") else str(v))
        ds.attrs[key] = value
    return ds
