"""The :class:`AETPredictor`: a quadratic regression of AET on ADG features, saved as JSON.

A model saved by the ``regression`` study predicts the AET of any plan::

    from mapf_gym.experiments import AETPredictor
    AETPredictor.load("results/regression/aet_model.json").predict(plan, instance)  # s

Fitting needs scikit-learn (pip extra ``experiments``); a saved model predicts with numpy
only. The model: features standardised, expanded into every monomial of degree <= 2, and a
ridge regression (``alpha``) on them.

As a planner objective (``get("lns", objective=predictor)``) it is evaluated incrementally:
:meth:`AETPredictor.tracker` keeps the ADG features up to date from the changed robots'
paths (:class:`~mapf_gym.adg.incremental.IncrementalFeatures`).
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from mapf_gym.errors import ConfigError, DataFormatError
from mapf_gym.experiments.deps import require

#: Regression feature name -> ADG feature (``ADG.features()`` key). ``type2_edges`` is the
#: dense count of the testbed the study follows; ``type2_edges_sparse`` the reduced one.
#: ``critical_path_mean`` (the AET if every action took its nominal time) and
#: ``nominal_time_mean`` are not in the study's sets; they make planner objectives.
FEATURE_COLUMNS = {
    "soc": "soc",
    "type1_edges": "type1_edges",
    "type2_edges": "type2_edges_dense",
    "type2_edges_sparse": "type2_edges",
    "rotations": "rotations",
    "conflict_pairs": "conflict_pairs",
    "robots": "robots",
    "critical_path_mean": "critical_path_mean",
    "nominal_time_mean": "nominal_time_mean",
}
FORMAT = "mapf-gym-aet-predictor/1"


class AETPredictor:
    """Predicted AET (seconds) of a plan from its ADG features.

    Args:
        features: regression feature names (keys of :data:`FEATURE_COLUMNS`).
        degree: polynomial degree (2: quadratic).
        alpha: ridge penalty on the standardised monomials.

    Raises:
        ConfigError: for an unknown feature, or ``degree < 1``.
    """

    def __init__(self, features: Sequence[str], degree: int = 2, alpha: float = 1e-3):
        unknown = [f for f in features if f not in FEATURE_COLUMNS]
        if unknown or not features:
            raise ConfigError(f"features must be among {sorted(FEATURE_COLUMNS)}, got {unknown}")
        if degree < 1:
            raise ConfigError(f"degree must be >= 1, got {degree}")
        self.features = tuple(features)
        self.degree = int(degree)
        self.alpha = float(alpha)
        self.mean = self.scale = self.powers = self.coef = None
        self.intercept = 0.0

    @property
    def fitted(self) -> bool:
        """Whether :meth:`fit` (or :meth:`load`) set the coefficients."""
        return self.coef is not None

    def matrix(self, table: Any) -> np.ndarray:
        """The feature matrix ``[rows, features]`` of a DataFrame of ADG-feature columns."""
        return np.column_stack(
            [np.asarray(table[FEATURE_COLUMNS[f]], dtype=float) for f in self.features]
        )

    def fit(
        self, table: Any, aet: Sequence[float], groups: Sequence[Any] | None = None
    ) -> AETPredictor:
        """Fit on a DataFrame of ADG-feature columns and the measured AET (s); returns self.

        Args:
            table: one row per executed plan, with the ADG-feature columns.
            aet: the measured AET of each row, seconds.
            groups: an instance label per row, or ``None``. Given, the fit is *within*
                instances (fixed effects): monomials and AET are centred per instance before
                the ridge fit, so the coefficients say how AET changes between plans of one
                instance, which is what a planner minimising it compares; the intercept
                matches the mean AET. Without, one regression across all rows.
        """
        pre = require("sklearn.preprocessing")
        lin = require("sklearn.linear_model")
        x = self.matrix(table)
        scaler = pre.StandardScaler().fit(x)
        poly = pre.PolynomialFeatures(self.degree, include_bias=False).fit(x)
        terms = poly.transform(scaler.transform(x))
        y = np.asarray(aet, dtype=float)
        self.mean, self.scale = scaler.mean_.copy(), scaler.scale_.copy()
        self.powers = poly.powers_.copy()
        if groups is None:
            model = lin.Ridge(alpha=self.alpha).fit(terms, y)
            self.coef, self.intercept = model.coef_.copy(), float(model.intercept_)
            return self
        _, gid = np.unique(np.asarray(groups), return_inverse=True)
        gid = gid.reshape(-1)
        size = np.bincount(gid).astype(float)
        t_mean = np.stack([np.bincount(gid, weights=c) for c in terms.T], axis=1) / size[:, None]
        y_mean = np.bincount(gid, weights=y) / size
        model = lin.Ridge(alpha=self.alpha, fit_intercept=False)
        model.fit(terms - t_mean[gid], y - y_mean[gid])
        self.coef = model.coef_.copy()
        self.intercept = float(y.mean() - terms.mean(axis=0) @ self.coef)
        return self

    def predict_matrix(self, x: np.ndarray) -> np.ndarray:
        """Predicted AET (s) of each row of a feature matrix (see :meth:`matrix`)."""
        if not self.fitted:
            raise ConfigError("AETPredictor: fit or load the model before predicting")
        z = (np.atleast_2d(np.asarray(x, dtype=float)) - self.mean) / self.scale
        terms = np.prod(z[:, None, :] ** self.powers[None, :, :], axis=2)
        return terms @ self.coef + self.intercept

    def predict_features(self, features: Mapping[str, float]) -> float:
        """Predicted AET (s) from one ``ADG.features()`` dict."""
        row = [float(features[FEATURE_COLUMNS[f]]) for f in self.features]
        return float(self.predict_matrix(np.array([row]))[0])

    def predict(self, plan: Any, instance: Any) -> float:
        """Predicted AET, seconds, of a plan on its instance (from its ADG's features)."""
        from mapf_gym.adg import build_adg

        return self.predict_features(build_adg(plan, instance).features())

    def tracker(self, instance: Any) -> AETTracker:
        """An incremental evaluator of this model on ``instance`` (a planner ``CostTracker``)."""
        return AETTracker(self, instance)

    def warm_up(self) -> None:
        """Load the tracker's compiled kernel (planners call this before their clock starts)."""
        from mapf_gym.adg.incremental import warm_up

        warm_up()

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready parameters."""
        if not self.fitted:
            raise ConfigError("AETPredictor: nothing to save, the model is not fitted")
        arrays = {k: getattr(self, k).tolist() for k in ("mean", "scale", "powers", "coef")}
        return {"format": FORMAT, "features": list(self.features), "degree": self.degree,
                "alpha": self.alpha, "intercept": self.intercept, **arrays}  # fmt: skip

    def save(self, path: str | Path) -> Path:
        """Write the fitted model as JSON; returns the path."""
        path = Path(path)
        path.write_text(json.dumps(self.to_dict(), indent=1), encoding="utf-8")
        return path

    @classmethod
    def load(cls, path: str | Path) -> AETPredictor:
        """Read a model written by :meth:`save`.

        Raises:
            DataFormatError: if the file is not a saved predictor.
        """
        path = Path(path)
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
            if data.get("format") != FORMAT:
                raise ValueError(f"expected format {FORMAT!r}, got {data.get('format')!r}")
            out = cls(data["features"], data["degree"], data["alpha"])
            for key in ("mean", "scale", "coef"):
                setattr(out, key, np.asarray(data[key], dtype=float))
            out.powers = np.asarray(data["powers"], dtype=np.int64)
            out.intercept = float(data["intercept"])
        except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
            raise DataFormatError(f"not an AET predictor: {exc}", path=path) from None
        return out


class AETTracker:
    """The predicted AET (s) of a plan whose robots' paths change a few at a time.

    The planners' ``CostTracker``: :meth:`update` takes ``{robot: RobotPath}``, :meth:`value`
    predicts from the features :class:`~mapf_gym.adg.incremental.IncrementalFeatures` keeps.
    A model on the sparse ``type2_edges_sparse`` (not tracked) builds the ADG on each call.

    Args:
        predictor: a fitted :class:`AETPredictor`.
        instance: the instance the plans solve.
    """

    def __init__(self, predictor: AETPredictor, instance: Any):
        from mapf_gym.adg.incremental import TRACKED_FEATURES, IncrementalFeatures

        if not predictor.fitted:
            raise ConfigError("AETPredictor: fit or load the model before predicting")
        self.predictor, self.instance = predictor, instance
        self.features = IncrementalFeatures(instance)
        need = {FEATURE_COLUMNS[f] for f in predictor.features}
        self._whole = not need <= set(TRACKED_FEATURES)
        self._need = tuple(f for f in TRACKED_FEATURES if f in need)
        self._paths: dict[int, Any] = {}

    def update(self, paths: Mapping[int, Any]) -> None:
        """Set (or replace) some robots' paths (``mapf_gym.plan.RobotPath``)."""
        if self._whole:
            self._paths.update(paths)
        else:
            self.features.set_paths(paths)

    def value(self) -> float:
        """Predicted AET (s) of the current plan."""
        if self._whole:
            from mapf_gym.plan import Plan

            plan = Plan(tuple(self._paths[i] for i in range(self.instance.num_robots)))
            return self.predictor.predict(plan, self.instance)
        return self.predictor.predict_features(self.features.features(self._need))
