"""The first-order Sugeno ANFIS network of the seed paper, eq. (1)-(5), and its file format.

Gaussian membership functions on each input, one rule per combination of MFs (the first
input's MF varies slowest, the last input's fastest), rule output g = p u + q du + r I + s,
and the normalised weighted sum of the rule outputs, in the paper's units (mm, mm/s, A, kN).
The damper built on it is :class:`mr_suspension_env.dampers.anfis.AnfisDamper`.

:meth:`AnfisNetwork.__call__` evaluates the network in numpy, for any number of inputs: the raw
network of :meth:`~mr_suspension_env.dampers.anfis.AnfisDamper.network_force` and what the
damper derives from it at construction (its post-yield slope, which its compiled force reads,
and its passivity margin). The damper's force is its compiled form
(:mod:`mr_suspension_env.dampers.anfis_form`), a different evaluation of the same network
(factorised over the inputs' memberships), which the tests hold equal to this one.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from mr_suspension_env.dampers.base import FloatArray, as_finite, broadcast_inputs

FILE_FORMAT = "mr_suspension_env.anfis"
FILE_VERSION = 1
#: Points evaluated per chunk, to bound the (points x rules) temporaries.
_CHUNK = 1 << 15


class AnfisFileError(ValueError):
    """An ANFIS parameter file (or dict) that is corrupt, incomplete or of the wrong kind."""


@dataclass(frozen=True)
class AnfisInput:
    """One input of the network: its name, unit and Gaussian membership functions."""

    name: str
    unit: str
    sigma: tuple[float, ...]  # MF widths, in ``unit``
    center: tuple[float, ...]  # MF centres, in ``unit``


class AnfisNetwork:
    """A first-order Sugeno ANFIS on a full grid of Gaussian MFs, eq. (1)-(5) of the paper.

    Args:
        inputs: the inputs in rule-grid order (the first varies slowest over the rules).
        consequents: array (n_rules, n_inputs + 1): per rule the coefficient of each input,
            then the constant (p, q, r, s in the paper).
        output_unit: unit of the output (kN for the published damper).
    """

    def __init__(
        self, inputs: Sequence[AnfisInput], consequents: ArrayLike, output_unit: str = "kN"
    ) -> None:
        self.inputs = tuple(inputs)
        self.consequents = np.array(consequents, dtype=float)
        self.output_unit = output_unit
        n_rules = math.prod(len(x.center) for x in self.inputs)
        if self.consequents.shape != (n_rules, len(self.inputs) + 1):
            raise AnfisFileError(
                f"consequents must have shape (n_rules, n_inputs + 1) = "
                f"({n_rules}, {len(self.inputs) + 1}) for MFs "
                f"{[len(x.center) for x in self.inputs]}; got {self.consequents.shape}"
            )
        self._centers = [np.array(x.center) for x in self.inputs]
        self._inv_two_var = [1.0 / (2.0 * np.array(x.sigma) ** 2) for x in self.inputs]
        self._coef = np.ascontiguousarray(self.consequents[:, :-1].T)
        self._const = self.consequents[:, -1].copy()

    @property
    def n_rules(self) -> int:
        return self.consequents.shape[0]

    def rule_weights(self, *x: FloatArray) -> FloatArray:
        """Normalised firing strengths, eq. (3): shape ``broadcast(x).shape + (n_rules,)``.

        The products of eq. (2) are formed as sums of log-memberships and normalised by their
        largest value first, which is the same ratio but never 0/0 far from the MF centres.
        """
        log_w = -((x[0][..., None] - self._centers[0]) ** 2) * self._inv_two_var[0]
        for xi, c, k in zip(x[1:], self._centers[1:], self._inv_two_var[1:], strict=True):
            log_mu = -((xi[..., None] - c) ** 2) * k
            log_w = (log_w[..., :, None] + log_mu[..., None, :]).reshape((*xi.shape, -1))
        w = np.exp(log_w - log_w.max(axis=-1, keepdims=True))
        return w / w.sum(axis=-1, keepdims=True)

    def __call__(self, *x: ArrayLike) -> FloatArray:
        """Network output, eq. (5), for inputs in the network's units (any broadcastable shapes)."""
        if len(x) != len(self.inputs):
            names = [i.name for i in self.inputs]
            raise TypeError(f"the network takes {len(names)} inputs {names}; got {len(x)}")
        arrays = broadcast_inputs(
            **{i.name: as_finite(i.name, xi) for i, xi in zip(self.inputs, x, strict=True)}
        )
        shape = arrays[0].shape
        flat = [a.ravel() for a in arrays]
        out = np.empty(flat[0].size)
        for start in range(0, out.size, _CHUNK):
            part = [a[start : start + _CHUNK] for a in flat]
            w = self.rule_weights(*part)
            g = np.stack(part, axis=-1) @ self._coef + self._const
            out[start : start + _CHUNK] = np.einsum("...r,...r->...", w, g)
        return out.reshape(shape)

    # ------------------------------------------------------------------------- file format
    def to_dict(self) -> dict[str, Any]:
        return {
            "format": FILE_FORMAT,
            "version": FILE_VERSION,
            "inputs": [
                {"name": i.name, "unit": i.unit, "sigma": list(i.sigma), "center": list(i.center)}
                for i in self.inputs
            ],
            "output": {"name": "force", "unit": self.output_unit},
            "rule_order": "grid, first input slowest, last input fastest",
            "consequents": self.consequents.tolist(),
        }

    @classmethod
    def from_dict(
        cls, document: Mapping[str, Any], source: str = "ANFIS parameters"
    ) -> AnfisNetwork:
        """Build a network from the parameter-file layout, validating every field."""

        def fail(message: str) -> AnfisFileError:
            return AnfisFileError(f"{source}: {message}")

        if not isinstance(document, Mapping):
            raise fail(f"must be a JSON object, got {type(document).__name__}")
        if document.get("format") != FILE_FORMAT:
            raise fail(f"'format' must be {FILE_FORMAT!r}; got {document.get('format')!r}")
        if document.get("version") != FILE_VERSION:
            raise fail(f"'version' must be {FILE_VERSION}; got {document.get('version')!r}")
        for key in ("inputs", "output", "consequents"):
            if key not in document:
                raise fail(f"missing key {key!r}")
        raw_inputs = document["inputs"]
        if not isinstance(raw_inputs, list) or not raw_inputs:
            raise fail("'inputs' must be a non-empty list")
        inputs = []
        for k, item in enumerate(raw_inputs):
            if not isinstance(item, Mapping) or not {"name", "unit", "sigma", "center"} <= set(
                item
            ):
                raise fail(f"inputs[{k}] must have 'name', 'unit', 'sigma' and 'center'")
            sigma, center = (
                _float_vector(item[f], f"inputs[{k}].{f}", fail) for f in ("sigma", "center")
            )
            if len(sigma) != len(center) or not sigma:
                raise fail(
                    f"inputs[{k}] ({item['name']}): 'sigma' and 'center' must be equally long and "
                    f"non-empty; got {len(sigma)} and {len(center)}"
                )
            if min(sigma) <= 0:
                raise fail(f"inputs[{k}] ({item['name']}): every sigma must be > 0; got {sigma}")
            inputs.append(AnfisInput(str(item["name"]), str(item["unit"]), sigma, center))
        output = document["output"]
        if not isinstance(output, Mapping) or "unit" not in output:
            raise fail("'output' must be an object with a 'unit'")
        rows = document["consequents"]
        if not isinstance(rows, list) or not all(isinstance(r, list) for r in rows):
            raise fail("'consequents' must be a list of rows")
        table = [_float_vector(r, f"consequents[{k}]", fail) for k, r in enumerate(rows)]
        try:
            return cls(
                inputs, np.array(table, dtype=float).reshape(len(table), -1), str(output["unit"])
            )
        except (AnfisFileError, ValueError) as error:
            raise fail(str(error)) from None


def _float_vector(value: Any, where: str, fail: Any) -> tuple[float, ...]:
    if not isinstance(value, list) or not all(
        isinstance(x, int | float) and not isinstance(x, bool) for x in value
    ):
        raise fail(f"{where} must be a list of numbers; got {value!r}")
    if not all(math.isfinite(x) for x in value):
        raise fail(f"{where} must hold finite numbers; got {value!r}")
    return tuple(float(x) for x in value)
