"""Train an ANFIS damper model from test data with torch (the only module that imports torch).

The network is the one of :mod:`mr_suspension_env.dampers.anfis`: Gaussian membership
functions on each input (any number of inputs and of MFs per input; 5-6-3 on displacement,
velocity and current by default), one first-order Sugeno rule per combination of MFs, the
first input varying slowest. Training follows Jang's hybrid rule, as MATLAB's ``anfis`` (which
the paper used) does: every epoch, the consequents are the least-squares solution for the
current premise, then one Adam step moves the premise parameters (centres and widths) down the
gradient of the mean squared error. ``method="gradient"`` trains every parameter by Adam
instead. Premise parameters are optimised in coordinates scaled by each input's data range
(centre / range, log(width / range)), so one learning rate suits mm, mm/s and A alike. All
arithmetic is float64 on the CPU; with a fixed ``seed`` training is deterministic.

Initial MFs partition each input's data range evenly, with widths such that neighbours cross
at half height (MATLAB's grid partition).

Test data are read by :mod:`mr_suspension_env.dampers.anfis_data` (its docstring gives the
CSV columns and how the training ring is found); its names are importable from here too.
"""

from __future__ import annotations

import json
import math
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch

from mr_suspension_env.dampers.anfis import DAMPER_INPUTS, AnfisDamper, AnfisInput, AnfisNetwork
from mr_suspension_env.dampers.anfis_data import (
    CURRENT_TOLERANCE,
    SAMPLE_DATA,
    DamperDataError,
    DamperTestData,
    differentiate,
    read_test_data,
)
from mr_suspension_env.dampers.base import COIL_RANGE

DTYPE = torch.float64


# --------------------------------------------------------------------------------- the model
class TorchAnfis(torch.nn.Module):
    """The ANFIS of eq. (1)-(5) in torch, with premise parameters in scaled coordinates."""

    def __init__(
        self,
        centers: Sequence[np.ndarray],
        sigmas: Sequence[np.ndarray],
        scales: np.ndarray,
        consequents: np.ndarray,
    ) -> None:
        super().__init__()
        self.scales = [float(s) for s in scales]
        self.mf_counts = [len(c) for c in centers]
        self.centers = torch.nn.ParameterList(
            [
                torch.nn.Parameter(torch.tensor(c / s, dtype=DTYPE))
                for c, s in zip(centers, scales, strict=True)
            ]
        )
        self.log_sigmas = torch.nn.ParameterList(
            [
                torch.nn.Parameter(torch.tensor(np.log(g / s), dtype=DTYPE))
                for g, s in zip(sigmas, scales, strict=True)
            ]
        )
        self.consequents = torch.nn.Parameter(torch.tensor(consequents, dtype=DTYPE))

    def weights(self, x: torch.Tensor) -> torch.Tensor:
        """Normalised firing strengths (n, n_rules), first input slowest."""
        log_w = None
        for k, scale in enumerate(self.scales):
            u = x[:, k : k + 1] / scale
            log_mu = -0.5 * ((u - self.centers[k]) / torch.exp(self.log_sigmas[k])) ** 2
            log_w = (
                log_mu
                if log_w is None
                else (log_w[:, :, None] + log_mu[:, None, :]).reshape(len(x), -1)
            )
        return torch.softmax(log_w, dim=1)

    def regressors(self, x: torch.Tensor) -> torch.Tensor:
        """(n, n_rules * (n_inputs + 1)) design matrix of the consequents for fixed premise."""
        w = self.weights(x)
        ones = torch.ones(len(x), 1, dtype=DTYPE)
        return (w[:, :, None] * torch.cat([x, ones], dim=1)[:, None, :]).reshape(len(x), -1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.regressors(x) @ self.consequents.reshape(-1)

    def to_network(self, names_units: Sequence[tuple[str, str]], output_unit: str) -> AnfisNetwork:
        inputs = []
        for k, (name, unit) in enumerate(names_units):
            scale = self.scales[k]
            centers = (self.centers[k].detach().numpy() * scale).tolist()
            sigmas = (torch.exp(self.log_sigmas[k]).detach().numpy() * scale).tolist()
            inputs.append(AnfisInput(name, unit, tuple(sigmas), tuple(centers)))
        return AnfisNetwork(inputs, self.consequents.detach().numpy().copy(), output_unit)


def grid_partition(
    x: np.ndarray, mf_counts: Sequence[int]
) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Evenly spaced centres over each input's range; neighbours cross at half height."""
    centers, sigmas = [], []
    for k, m in enumerate(mf_counts):
        lo, hi = float(x[:, k].min()), float(x[:, k].max())
        span = hi - lo if hi > lo else 1.0
        c = np.linspace(lo, hi, m) if m > 1 else np.array([0.5 * (lo + hi)])
        spacing = span / max(m - 1, 1)
        centers.append(c)
        sigmas.append(np.full(m, spacing / (2 * math.sqrt(2 * math.log(2)))))
    return centers, sigmas


@dataclass
class TrainingResult:
    """A trained network and its training history."""

    network: AnfisNetwork
    rmse: list[float] = field(default_factory=list)  # per epoch, output units
    seconds: float = 0.0

    @property
    def epochs_per_second(self) -> float:
        return len(self.rmse) / self.seconds if self.seconds > 0 else math.inf


def _training_data(
    x: np.ndarray, y: np.ndarray, mf_counts: Sequence[int], epochs: int, method: str
) -> tuple[np.ndarray, np.ndarray]:
    """``x`` and ``y`` as float arrays, or ValueError saying what :func:`train_anfis` needs."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    if x.ndim != 2 or y.shape != (len(x),) or len(mf_counts) != x.shape[1]:
        raise ValueError(
            f"need x (n, {len(mf_counts)}) and y (n,) for {len(mf_counts)} inputs; "
            f"got {x.shape} and {y.shape}"
        )
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
        raise ValueError("training data must be finite")
    if method not in ("hybrid", "gradient"):
        raise ValueError(f"method must be 'hybrid' or 'gradient'; got {method!r}")
    if epochs < 1 or min(mf_counts) < 1:
        raise ValueError(
            f"need epochs >= 1 and at least one MF per input; got {epochs}, {mf_counts}"
        )
    return x, y


def _least_squares_consequents(
    model: TorchAnfis, phi: torch.Tensor, y: torch.Tensor, ridge: float
) -> None:
    """Set the consequents to the ridge least-squares fit of ``y`` on the regressors ``phi``
    (the hybrid rule's step for the present premise)."""
    with torch.no_grad():
        fixed = phi.detach()
        gram = fixed.T @ fixed
        gram += ridge * torch.mean(torch.diagonal(gram)) * torch.eye(len(gram), dtype=DTYPE)
        theta = torch.linalg.solve(gram, fixed.T @ y)
        model.consequents.copy_(theta.reshape(model.consequents.shape[0], -1))


def train_anfis(
    x: np.ndarray,
    y: np.ndarray,
    mf_counts: Sequence[int] = (5, 6, 3),
    epochs: int = 3500,
    method: str = "hybrid",
    learning_rate: float = 0.01,
    seed: int = 0,
    input_names: Sequence[tuple[str, str]] = DAMPER_INPUTS,
    output_unit: str = "kN",
    ridge: float = 1e-9,
    initial: tuple[list[np.ndarray], list[np.ndarray]] | None = None,
    callback: Callable[[int, float], None] | None = None,
) -> TrainingResult:
    """Train an ANFIS on inputs ``x`` (n, n_inputs) and targets ``y`` (n,).

    Args:
        mf_counts: MFs per input. method: "hybrid" (least squares + Adam on the premise) or
        "gradient" (Adam on everything). learning_rate: Adam's step size in scaled premise
        coordinates. seed: seeds torch (the initial consequents of the gradient method).
        ridge: Tikhonov weight of the least-squares step, relative to the mean diagonal.
        initial: (centres, sigmas) per input instead of the grid partition.
        callback: called as callback(epoch, rmse) after every epoch.
    """
    x, y = _training_data(x, y, mf_counts, epochs, method)
    torch.manual_seed(seed)
    centers, sigmas = initial if initial is not None else grid_partition(x, mf_counts)
    scales = np.maximum(np.ptp(x, axis=0), 1e-12)
    n_rules = math.prod(mf_counts)
    consequents = 1e-3 * torch.randn(n_rules, x.shape[1] + 1, dtype=DTYPE).numpy()
    model = TorchAnfis(centers, sigmas, scales, consequents)
    xt, yt = torch.tensor(x, dtype=DTYPE), torch.tensor(y, dtype=DTYPE)
    premise = [*model.centers, *model.log_sigmas]
    parameters = premise if method == "hybrid" else [*premise, model.consequents]
    optimiser = torch.optim.Adam(parameters, lr=learning_rate)
    result = TrainingResult(model.to_network(input_names, output_unit))
    start = time.perf_counter()
    for epoch in range(epochs):
        phi = model.regressors(xt)  # depends on the premise (and so carries its gradient)
        if method == "hybrid":
            _least_squares_consequents(model, phi, yt, ridge)
        optimiser.zero_grad()
        loss = torch.mean((phi @ model.consequents.reshape(-1) - yt) ** 2)
        loss.backward()
        rmse = math.sqrt(float(loss.detach()))
        result.rmse.append(rmse)
        if callback is not None:
            callback(epoch, rmse)
        if epoch + 1 < epochs or method == "gradient":
            optimiser.step()
    if method == "gradient":  # report the loss of the parameters returned
        with torch.no_grad():
            result.rmse[-1] = math.sqrt(float(torch.mean((model(xt) - yt) ** 2)))
    result.seconds = time.perf_counter() - start
    result.network = model.to_network(input_names, output_unit)
    return result


def fit_damper(
    data: DamperTestData, out: str | Path | None = None, **options: Any
) -> tuple[AnfisDamper, TrainingResult]:
    """Train a damper ANFIS on test data; optionally write its parameter file to ``out``.

    The data must span what the damper's domain strategy needs (at least two currents and two
    frequencies); this is checked before training, as is that ``out`` can be written."""
    domain = data.training_domain()
    lo, hi = domain["current_a"]
    if not lo < hi:
        raise DamperDataError(
            f"the data hold one current only ({lo:g} A); a damper model needs tests at two or "
            "more currents (the paper: 0-0.8 A)"
        )
    if (lo, hi) != COIL_RANGE:  # what make_damper would refuse, found before the training
        raise DamperDataError(
            f"the data's currents span {lo:g}-{hi:g} A; a damper of this package covers the "
            f"coil's {COIL_RANGE[0]:g}-{COIL_RANGE[1]:g} A (the action space): test at both "
            f"ends (within {CURRENT_TOLERANCE:g} A)"
        )
    f_lo, f_hi = domain["frequency_hz"]
    if f_hi < 1.05 * f_lo:  # records at one frequency differ by the estimate's scatter only
        raise DamperDataError(
            f"the data hold one frequency only ({f_lo:.3g}-{f_hi:.3g} Hz); the training ring "
            "needs tests at two or more frequencies, 5 % apart or more (the paper: 0.5-1.5 Hz)"
        )
    if out is not None:
        check_writable(out)
    result = train_anfis(data.inputs, data.force, **options)
    if not np.all(np.isfinite(result.rmse)) or not _finite_network(result.network):
        raise DamperDataError(
            "the training diverged (a non-finite membership or consequent, or RMSE): nothing "
            "written; try a smaller --learning-rate, fewer MFs or the hybrid method"
        )
    document = result.network.to_dict() | {
        "source": "trained by mr_suspension_env.dampers.anfis_training",
        "training_domain": domain,
        "training": {
            "samples": len(data.force),
            "epochs": len(result.rmse),
            "final_rmse_kn": result.rmse[-1],
            "options": {k: v for k, v in options.items() if k not in ("callback", "initial")},
        },
    }
    damper = AnfisDamper.from_dict(document, "trained network")
    if out is not None:
        Path(out).write_text(json.dumps(document, indent=1) + "\n")
    return damper, result


def _finite_network(network) -> bool:
    """Whether every membership parameter and consequent of ``network`` is finite."""
    values = [np.asarray(network.consequents, dtype=float)]
    values += [np.asarray(x.center, dtype=float) for x in network.inputs]
    values += [np.asarray(x.sigma, dtype=float) for x in network.inputs]
    return all(np.all(np.isfinite(v)) for v in values)


def check_writable(path: str | Path) -> None:
    """DamperDataError unless a file can be written at ``path`` (its folder exists and is
    writable)."""
    target = Path(path).expanduser().resolve()
    if target.is_dir():
        raise DamperDataError(f"cannot write {path}: it is a folder; name the file to write")
    folder = target.parent
    if not folder.is_dir():
        raise DamperDataError(f"cannot write {path}: the folder {folder} does not exist")
    if not os.access(folder, os.W_OK):
        raise DamperDataError(f"cannot write {path}: the folder {folder} is not writable")


__all__ = [
    "SAMPLE_DATA",
    "DamperDataError",
    "DamperTestData",
    "TorchAnfis",
    "TrainingResult",
    "check_writable",
    "differentiate",
    "fit_damper",
    "read_test_data",
    "train_anfis",
]
